# @package _global_
# Tracking-only baseline on the paper's JAAD protocol: box features (with the ego-vehicle
# state), no pose at all. python -m pedstate.train experiment=jaad_box data.root=/path/to/JAAD
# Chosen on the validation hold-out only (best val balanced accuracy, seeds 0 / 1):
#   lr 1e-3, 30 epochs, embed 48 (earlier: 0.809 with the 45 old features vs 0.764 at the paper's
#   lr 2e-4 / 20 epochs / embed 16); the 66 box features: 0.841 with the same settings;
#   + class-weighted loss instead of window sub-sampling, dropout 0.2: 0.860 / 0.849 (chosen);
#   not better: + cosine lr 0.849 / 0.845, + lr 5e-4 0.840 / 0.869, embed 64 + dropout 0.2
#   (sub-sampled) 0.835, training windows up to 128 frames 0.817, 64-256 frames (weighted) 0.836.
defaults:
  - jaad_paper
  - override /features: box

optimizer:
  lr: 1e-3
model:
  embed_dim: 48
  dropout: 0.2
loader:
  balance: weight
trainer:
  max_epochs: 30
