# The embedded default: generated pedestrians written as a JAAD tree + AlphaPose JSON.
_target_: pedstate.data.SyntheticSource
cache_dir: ${paths.cache_dir}
num_videos: 960
seed: 0
# which split files make each subset, e.g. {test: [train, val, test]} to score every video; null = train/val/test
subsets: null
# the share of generated pedestrians moving as recorded people, and from which library: set by the
# motion group (motion=procedural|library|mixed); 0 and the shipped library where it is absent
library_fraction: ${oc.select:motion.library_fraction,0.0}
motion_library: ${oc.select:motion.library,null}
# walkers' step width: narrow (as people walk at their preferred speed; library walkers as recorded)
# | drawn (from the standers' range, feet together to wide, so the feet's spacing carries no class)
step_width: narrow
# the share of videos filmed from a parked car (the camera stands still: a pedestrian's growth or
# shrinking in the image is then their own approach or retreat); 0: the car drives, slows and stops
parked_fraction: 0.0
# the pose estimator's localisation error (jitter) as a multiple of the generator's own, whose
# per-track level is drawn log-uniform from near hand-annotation quality to heavy detector noise
noise_scale: 1.0
# the boxes the tracks carry where a pose is attached: annotation (the generated annotator's) |
# detector (the pose entries' own, as predict reads pose files: what a box group will be run on)
box_source: annotation
