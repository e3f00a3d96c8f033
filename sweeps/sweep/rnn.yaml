# @package _global_
# GRU vs LSTM at three hidden sizes x 3 seeds (18 jobs), with the default recipe (conf/).
#   python -m pedstate.train -m sweep=rnn [preset=quick]
hydra:
  sweeper:
    params:
      model: gru,lstm
      model.hidden_size: 32,64,128
      seed: 0,1,2
  sweep:
    dir: outputs/${task_name}/multiruns/${now:%Y-%m-%d_%H-%M-%S}_rnn_${pid:}
