# Adam with the paper's L2 5e-4. lr 1e-3 lets the default run converge in a minute;
# the paper's 2e-4 over 80 epochs is experiment=paper.
_target_: torch.optim.Adam
_partial_: true
lr: 1e-3
weight_decay: 5e-4
