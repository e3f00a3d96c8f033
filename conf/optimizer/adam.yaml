# Paper: Adam, lr 2e-4, L2 5e-4.
_target_: torch.optim.Adam
_partial_: true
lr: 2e-4
weight_decay: 5e-4
