# python -m pedstate.train [group=option ...] [key=value ...]
defaults:
  - _self_
  - paths: default
  - data: default
  - loader: default
  - features: all
  - model: gru
  - optimizer: adam
  - scheduler: step
  - trainer: cpu
  - logger: tensorboard
  - callbacks: default
  - hydra: default
  - experiment: null

task_name: train
seed: 0
# Resume: a checkpoint path, or "last" for this run directory's last.ckpt.
ckpt_path: null
# Score the best checkpoint on the test subset when training ends.
test: true
# What a sweeper optimises (returned by the job).
objective: val/balanced_accuracy
