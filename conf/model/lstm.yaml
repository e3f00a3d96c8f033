defaults:
  - gru

rnn: lstm
