# @package _global_
# Shrinks a grid sweep (ablation, rnn, embedding, schedule) to a smoke test: 2 seeds, 1 epoch.
#   python -m pedstate.train -m sweep=ablation preset=quick
hydra:
  sweeper:
    params:
      seed: 0,1
trainer:
  max_epochs: 1
  enable_progress_bar: false
