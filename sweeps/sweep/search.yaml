# @package _global_
# Hyper-parameter search with the Optuna sweeper (TPE), maximising the job's return value,
# the objective val/balanced_accuracy. The study lives in memory (storage: null): the
# sweeper pins optuna<3, whose RDB (sqlite) storage breaks with SQLAlchemy 2.x; for a
# persistent study install sqlalchemy<2 and pass hydra.sweeper.storage=sqlite:///search.db.
#   python -m pedstate.train -m sweep=search
#   python -m pedstate.train -m sweep=search hydra.sweeper.n_trials=4 trainer.max_epochs=1   # quick
defaults:
  - override /hydra/sweeper: optuna

hydra:
  sweeper:
    direction: maximize
    study_name: pedstate_search
    storage: null
    n_trials: 30
    n_jobs: 1
    sampler:
      seed: 0
    params:
      optimizer.lr: tag(log, interval(1e-4, 1e-2))
      model.hidden_size: choice(32, 64, 128)
      model.embed_dim: choice(8, 16, 32)
      model.dropout: interval(0.0, 0.6)
  sweep:
    dir: outputs/${task_name}/multiruns/${now:%Y-%m-%d_%H-%M-%S}_search_${pid:}
