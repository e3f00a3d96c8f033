model_checkpoint:
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  dirpath: ${paths.output_dir}/checkpoints
  filename: best-epoch{epoch:03d}
  auto_insert_metric_name: false
  monitor: val/balanced_accuracy
  mode: max
  save_last: true
lr_monitor:
  _target_: lightning.pytorch.callbacks.LearningRateMonitor
  logging_interval: step
checkpoint_on_interrupt:
  _target_: pedstate.training.callbacks.CheckpointOnInterrupt
  dirpath: ${paths.output_dir}/checkpoints
