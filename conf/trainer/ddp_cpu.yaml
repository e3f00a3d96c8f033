# DDP simulated on one machine's CPUs: 2 processes talking over gloo (tests use this).
#   python -m pedstate.train trainer=ddp_cpu
defaults:
  - ddp

accelerator: cpu
devices: 2
