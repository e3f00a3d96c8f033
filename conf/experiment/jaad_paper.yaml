# @package _global_
# The paper's JAAD protocol: split high_visibility, train on train+val minus a validation
# hold-out (every 10th of those videos by sorted name), test on test, frames with occlusion != full.
# python -m pedstate.train experiment=jaad_paper data.root=/path/to/JAAD [data.poses=...]
defaults:
  - override /data: jaad

data:
  split: high_visibility
  subsets:
    train: [train, val]
    test: [test]
  holdout_every: 10
  max_occlusion: part
  min_height: 0
