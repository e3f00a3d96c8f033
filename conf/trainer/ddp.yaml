# Many GPUs / nodes with Lightning's DDP, one process per device:
#   python -m pedstate.train trainer=ddp trainer.devices=4 [trainer.num_nodes=2]
# loader.batch_size is per process: the effective batch is batch_size x devices x num_nodes;
# the learning rate is not rescaled for you (see docs/scaling.md).
defaults:
  - gpu

strategy: ddp
devices: auto
num_nodes: 1
# GroupEmbedding's BatchNorm1d runs on each process's real steps; SyncBatchNorm pools those
# statistics over all processes, so normalisation matches one big batch.
sync_batchnorm: true
