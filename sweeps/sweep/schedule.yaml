# @package _global_
# Learning-rate schedule (the paper's step decay, cosine, none) x optimizer x learning rate
# x 2 seeds (54 jobs). Each optimizer keeps its own weight decay (conf/optimizer/).
#   python -m pedstate.train -m sweep=schedule [preset=quick]
hydra:
  sweeper:
    params:
      scheduler: step,cosine,none
      optimizer: adam,adamw,sgd
      optimizer.lr: 2e-4,2e-3,2e-2
      seed: 0,1
  sweep:
    dir: outputs/${task_name}/multiruns/${now:%Y-%m-%d_%H-%M-%S}_schedule_${pid:}
