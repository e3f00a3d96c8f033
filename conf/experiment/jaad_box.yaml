# @package _global_
# Tracking-only baseline on the paper's JAAD protocol: box features (with the ego-vehicle
# state), no pose at all. python -m pedstate.train experiment=jaad_box data.root=/path/to/JAAD
defaults:
  - jaad_paper
  - override /features: box

trainer:
  max_epochs: 20
