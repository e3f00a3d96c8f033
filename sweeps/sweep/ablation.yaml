# @package _global_
# The paper's Table III: every feature ablation x 3 seeds, with the paper's recipe
# (experiment=paper: Adam 2e-4, 80 epochs, step decay).
#   python -m pedstate.train -m sweep=ablation                  # 15 jobs
#   python -m pedstate.train -m sweep=ablation preset=quick     # 10 jobs of 1 epoch
#   python -m pedstate.report outputs/train/multiruns/<that sweep's dir>
defaults:
  - override /experiment: paper

hydra:
  sweeper:
    params:
      features: all,no_position,no_distance,no_angle,no_dynamic
      seed: 0,1,2
  sweep:
    dir: outputs/${task_name}/multiruns/${now:%Y-%m-%d_%H-%M-%S}_ablation_${pid:}
