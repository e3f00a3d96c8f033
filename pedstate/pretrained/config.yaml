task_name: train
seed: 0
resume: null
ckpt_path: null
init_weights: null
test: true
calibrate: true
objective: val/balanced_accuracy
plots: true
paths:
  root_dir: <cwd>
  output_dir: <run>
  cache_dir: <cache>
data:
  _target_: pedstate.data.SyntheticSource
  cache_dir: <cache>
  num_videos: 960
  seed: 0
  subsets: null
  library_fraction: 0.8
  motion_library: null
  step_width: narrow
  parked_fraction: 0.5
motion:
  library_fraction: 0.8
  library: null
loader:
  _target_: pedstate.data.PoseDataModule
  _partial_: true
  batch_size: 32
  eval_batch_size: 64
  max_len: 64
  min_len: 30
  flip: true
  balance: subsample
  num_workers: 0
  feature_cache: false
  feature_cache_dir: <cache>/features
  windows_from_start: true
  body_shape: null
features:
  _target_: pedstate.features.FeatureConfig
  groups:
  - position
  - distance
  - angle
  - angle_dynamic
  - scale
  - age
  dynamic: true
  conf_threshold: 0.2
model:
  _target_: pedstate.model.MotionStateNet
  embed_dim: 16
  hidden_size: 64
  num_layers: 1
  rnn: gru
  dropout: 0.5
optimizer:
  _target_: torch.optim.Adam
  _partial_: true
  lr: 0.001
  weight_decay: 0.0005
scheduler:
  interval: step
  factory:
    _target_: torch.optim.lr_scheduler.StepLR
    _partial_: true
    step_size: 3000
    gamma: 0.9
module:
  _target_: pedstate.training.module.MotionStateModule
  _convert_: all
  net:
    _target_: pedstate.model.MotionStateNet
    embed_dim: 16
    hidden_size: 64
    num_layers: 1
    rnn: gru
    dropout: 0.5
  optimizer:
    _target_: torch.optim.Adam
    _partial_: true
    lr: 0.001
    weight_decay: 0.0005
  scheduler:
    _target_: torch.optim.lr_scheduler.StepLR
    _partial_: true
    step_size: 3000
    gamma: 0.9
  scheduler_interval: step
trainer:
  _target_: lightning.Trainer
  default_root_dir: <run>
  max_epochs: 60
  accelerator: cpu
  devices: 1
  reload_dataloaders_every_n_epochs: 1
  log_every_n_steps: 1
  check_val_every_n_epoch: 1
  deterministic: false
  enable_progress_bar: true
logger:
  tensorboard:
    _target_: pedstate.training.tensorboard.TensorBoardLogger
    save_dir: <run>
    name: tensorboard
    version: ''
    default_hp_metric: false
callbacks:
  model_checkpoint:
    _target_: pedstate.training.callbacks.BestCheckpoint
    dirpath: <run>/checkpoints
    filename: best-epoch{epoch:03d}
    auto_insert_metric_name: false
    monitor: val/balanced_accuracy
    mode: max
    tie_break: val/loss
  last_checkpoint:
    _target_: lightning.pytorch.callbacks.ModelCheckpoint
    dirpath: <run>/checkpoints
    filename: last
    save_top_k: 1
    enable_version_counter: false
  learning_rate:
    _target_: pedstate.training.callbacks.LearningRate
  best_epoch:
    _target_: pedstate.training.callbacks.BestEpoch
    monitor: val/balanced_accuracy
    mode: max
    tie_break: val/loss
  checkpoint_on_interrupt:
    _target_: pedstate.training.callbacks.CheckpointOnInterrupt
    dirpath: <run>/checkpoints
  weight_averaging:
    _target_: pedstate.training.callbacks.AveragedWeights
    decay: 0.998
