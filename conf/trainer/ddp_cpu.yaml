# DDP simulated on one machine's CPUs: 2 processes talking over gloo (tests use this).
#   python -m pedstate.train trainer=ddp_cpu
defaults:
  - ddp

accelerator: cpu
devices: 2
# PyTorch's SyncBatchNorm runs on GPUs only: on CPU each process normalises with its own
# batch's statistics (running statistics still agree: DDP broadcasts rank 0's buffers).
sync_batchnorm: false
