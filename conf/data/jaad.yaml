# A JAAD checkout: data=jaad data.root=/path/to/JAAD [data.poses=/path/to/poses data.pose_format=openpose]
_target_: pedstate.data.JaadSource
root: ???
# split_ids/<split>/: default | all_videos | high_visibility
split: default
# subset -> the split files it is made of, e.g. {train: [train, val], test: [test]};
# null = {train: [train], val: [val], test: [test]}
subsets: null
# every N-th train video (by sorted name) becomes the val subset; needs subsets without val
holdout_every: null
# which of those N interleaved groups is held out: 0..N-1 (null = N-1); sweep=cv sweeps it
holdout_fold: null
# train on this share of the train videos (a fixed, nested choice): e.g. -m data.train_fraction=0.25,0.5,1
train_fraction: 1.0
# pose-estimator output, one entry per video (docs/data.md); null = no poses (features=box)
poses: null
pose_format: alphapose  # alphapose | openpose | coco
# which frames count (train and score): occlusion at most this (none | part | full), box height floor (px)
max_occlusion: part
min_height: 0
# true: frames without a matched pose are not trained or scored either
require_pose: false
# box overlap needed to attach a pose to an annotated track
min_iou: 0.3
# the boxes where a pose is attached: annotation (the annotator's) | detector (the pose entry's own,
# as predict reads pose files: what a box group will be run on)
box_source: annotation
# false: count and log bad entries instead of stopping at the first one
strict: true
cache_dir: ${paths.cache_dir}
