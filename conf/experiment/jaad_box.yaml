# @package _global_
# Tracking-only baseline on the paper's JAAD protocol: box features (with the ego-vehicle
# state), no pose at all. python -m pedstate.train experiment=jaad_box data.root=/path/to/JAAD
# lr, epochs and embedding width chosen on the validation hold-out (best val balanced accuracy
# 0.809 vs 0.764 with the paper's lr 2e-4 / 20 epochs / embed 16).
defaults:
  - jaad_paper
  - override /features: box

optimizer:
  lr: 1e-3
model:
  embed_dim: 48
trainer:
  max_epochs: 30
