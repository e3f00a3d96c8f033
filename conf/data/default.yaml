# The embedded default: generated pedestrians written as a JAAD tree + AlphaPose JSON.
_target_: pedstate.data.SyntheticSource
cache_dir: ${paths.cache_dir}
num_videos: 960
seed: 0
# which split files make each subset, e.g. {test: [train, val, test]} to score every video; null = train/val/test
subsets: null
