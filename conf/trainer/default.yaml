_target_: lightning.Trainer
default_root_dir: ${paths.output_dir}
max_epochs: 60
accelerator: cpu
devices: 1
# New window offsets, flips and class sub-sampling every epoch.
reload_dataloaders_every_n_epochs: 1
log_every_n_steps: 1  # train/loss_step at every update: points on short runs too
check_val_every_n_epoch: 1
deterministic: false
enable_progress_bar: true
