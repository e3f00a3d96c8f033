# @package _global_
# The paper's Table III: every feature ablation x 3 seeds, the paper's recipe (80 epochs).
#   python -m pedstate.train -m sweep=ablation                  # 15 jobs
#   python -m pedstate.train -m sweep=ablation preset=quick     # 10 jobs of 1 epoch
#   python -m pedstate.report outputs/train/multiruns/<that sweep's dir>
hydra:
  sweeper:
    params:
      features: all,no_position,no_distance,no_angle,no_dynamic
      seed: 0,1,2
  sweep:
    dir: outputs/${task_name}/multiruns/${now:%Y-%m-%d_%H-%M-%S}_ablation_${pid:}
trainer:
  max_epochs: 80
