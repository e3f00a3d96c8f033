_target_: torch.optim.AdamW
_partial_: true
lr: 2e-4
weight_decay: 1e-2
