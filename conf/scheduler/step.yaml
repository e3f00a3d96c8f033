# Paper: lr x0.9 every 3000 optimizer steps.
interval: step
factory:
  _target_: torch.optim.lr_scheduler.StepLR
  _partial_: true
  step_size: 3000
  gamma: 0.9
