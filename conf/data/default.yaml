# The embedded default: generated pedestrians written as a JAAD tree + AlphaPose JSON.
_target_: pedstate.data.SyntheticSource
cache_dir: ${paths.cache_dir}
num_videos: 120
seed: 0
