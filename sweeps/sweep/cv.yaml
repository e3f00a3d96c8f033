# @package _global_
# 5-fold cross-validation by video, to choose settings without the test set: the train and val
# videos are pooled, and fold k validates on those at sorted positions k, k+5, k+10, ...
# Jobs neither load nor score the test set (an empty test subset, test=false); the report scores
# each fold's best checkpoint on its held-out videos, mean ± std over folds (and seeds) per configuration:
#   python -m pedstate.train -m sweep=cv experiment=jaad_box data.root=/path/to/JAAD model.dropout=0.2,0.5
#   python -m pedstate.report <multirun dir>          (writes report-val.md: validation metrics)
data:
  subsets:
    train: [train, val]
    test: []  # replaces the list of any preset, e.g. experiment=jaad_paper's [test]
  holdout_every: 5
  holdout_fold: null  # swept: 0..holdout_every-1
test: false
hydra:
  sweeper:
    params:
      data.holdout_fold: range(${data.holdout_every})
  sweep:
    dir: outputs/${task_name}/multiruns/${now:%Y-%m-%d_%H-%M-%S}_cv_${pid:}
