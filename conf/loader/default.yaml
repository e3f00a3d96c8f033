# The LightningDataModule: training windows and batches (paper: batch 32, windows of 30-64
# frames, flip, balance). The track source (data=...), the features and the seed are passed in
# at instantiate time (pedstate.training.run).
_target_: pedstate.data.PoseDataModule
_partial_: true
batch_size: 32
eval_batch_size: 64
max_len: 64
min_len: 30
flip: true
balance: subsample  # subsample | weight | none
num_workers: 0
# Features on disk per track, memory-mapped (datasets larger than RAM; later runs skip parsing).
feature_cache: false
feature_cache_dir: ${paths.cache_dir}/features
# Every training track's first frames begin a window (else windows start at a random offset
# and a track's first second is trained on less often than the rest).
windows_from_start: false
# Copies of each training track with another apparent build, beside it (augment=body_shape).
body_shape: null
