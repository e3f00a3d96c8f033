# Paper II-C: per-group Linear(16)+BatchNorm+tanh, dropout 0.5, GRU(64).
_target_: pedstate.model.MotionStateNet
embed_dim: 16
hidden_size: 64
num_layers: 1
rnn: gru
dropout: 0.5
