# The best epoch by validation balanced accuracy; on a tie the lower validation loss, then the later epoch.
model_checkpoint:
  _target_: pedstate.training.callbacks.BestCheckpoint
  dirpath: ${paths.output_dir}/checkpoints
  filename: best-epoch{epoch:03d}
  auto_insert_metric_name: false
  monitor: val/balanced_accuracy
  mode: max
  tie_break: val/loss
# Every epoch's end, replacing the one before (ModelCheckpoint's own save_last writes only when a
# best checkpoint is written, so it would lag behind a run whose validation stops improving).
last_checkpoint:
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  dirpath: ${paths.output_dir}/checkpoints
  filename: last
  save_top_k: 1
  enable_version_counter: false
# train/lr and train/lr_factor (of the starting rate) once per epoch, where a scheduler changes it
learning_rate:
  _target_: pedstate.training.callbacks.LearningRate
# val/best_<monitor> and val/best_epoch: the best epoch so far, by the checkpoint callback's rule
best_epoch:
  _target_: pedstate.training.callbacks.BestEpoch
  monitor: ${callbacks.model_checkpoint.monitor}
  mode: ${callbacks.model_checkpoint.mode}
  tie_break: ${callbacks.model_checkpoint.tie_break}
checkpoint_on_interrupt:
  _target_: pedstate.training.callbacks.CheckpointOnInterrupt
  dirpath: ${paths.output_dir}/checkpoints
