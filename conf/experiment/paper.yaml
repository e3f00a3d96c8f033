# @package _global_
# The paper's full recipe: Adam 2e-4, L2 5e-4, 80 epochs, batch 32, lr x0.9 / 3000 steps.
defaults:
  - override /optimizer: adam
  - override /scheduler: step
  - override /model: gru
  - override /features: all

optimizer:
  lr: 2e-4
  weight_decay: 5e-4
trainer:
  max_epochs: 80
loader:
  batch_size: 32
