# @package _global_
# Per-group embedding width (the paper: 16) x 3 seeds (12 jobs), with the default recipe.
#   python -m pedstate.train -m sweep=embedding [preset=quick]
hydra:
  sweeper:
    params:
      model.embed_dim: 4,8,16,32
      seed: 0,1,2
  sweep:
    dir: outputs/${task_name}/multiruns/${now:%Y-%m-%d_%H-%M-%S}_embedding_${pid:}
