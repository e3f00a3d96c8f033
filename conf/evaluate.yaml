# python -m pedstate.evaluate ckpt_path=<run dir>/checkpoints/<best>.ckpt [data=jaad data.root=...]
# python -m pedstate.evaluate ckpt_path=<...>.ckpt input=<pose files> labels=<CSV> [group_by=<regex>]
# Re-runs the test protocol on a checkpoint: every frame of every test track predicted once,
# causally; metrics.json and plots/ in this run's own directory (outputs/evaluate/runs/...).
defaults:
  - _self_
  - paths: default
  # null: the data of the checkpoint's training run (<run dir>/config.yaml); or data=default|jaad.
  - data: null
  - motion: mixed  # with data=default: how its pedestrians move, as in training (conf/train.yaml)
  - hydra: default

task_name: evaluate
ckpt_path: null  # null: the shipped model's checkpoint (pedstate.pretrained); then pass data=...
# Which subset of the data source to score (the data config's subsets: train, val, test).
subset: test
batch_size: 64
# P(walking) at or above this counts as "walking".
threshold: 0.5
# Also score the states of two-threshold hysteresis (walking from p >= enter, standing from
# p < leave, else unchanged): metrics, flicker and latency under "hysteresis" in metrics.json.
hysteresis: null  # e.g. {enter: 0.7, leave: 0.3}
plots: true
# How many tracks the timeline figure shows (tracks with a walk/stand change first).
timelines: 6
# The clips with the most frames wrong, drawn as `python -m pedstate.view` draws them: contact
# sheets worst_clips/<rank>_<clip>.png in the run directory and TensorBoard images worst_clips/...
worst_clips: 3   # how many (with plots: true); 0: none
worst_clips_video: null  # also the whole clip: mp4 (needs the `view` extra) | gif | null: sheets only

# --- labelled pose files (pedstate.evaluation.files) ------------------------------------------
# input: pose files as predict reads them (an AlphaPose/COCO JSON, a directory of them, OpenPose
# directories); labels: a CSV clip,track,frame,action (walking | standing). Both given: the
# clips are predicted exactly as `python -m pedstate.predict` does, then scored; `data` and
# `subset` are not used.
input: null
labels: null
# A regular expression searched in each clip name: metrics per group (its first group, else the
# whole match), e.g. group_by='_(c\d\d_[a-z_]+)$' for realdev's camera views.
group_by: null
# As in conf/predict.yaml:
format: auto
backend: auto
max_gap: 12
min_similarity: 0.3
min_length: 1
max_age: 30
image_width: 1920
strict: false    # false: malformed detections and label rows are skipped and counted; true: an error
# --- robustness report (pedstate.tracks.perturb; labelled pose files only) ----------------------
# Re-scores the labelled files under changes a body or a pose estimator makes that must not
# change walking vs standing: metrics.json "robustness", robustness.md (group x perturbation,
# "score (drop)"), plots/robustness.png and TensorBoard robustness/<name>/<group>/... .
# null: off. default: hip_narrow (x0.7), hip_wide (x1.3), shoulder_narrow (x0.75), shoulder_wide
# (x1.3), both_narrow, limbs_long/limbs_short (+-15 %), torso_long/torso_short (+-15 %),
# hips_outline, no_face, leg_missing (1 s), jitter_x2, mirrored. Extra sets: fps (fps_15, fps_25,
# fps_60), size (height_40, height_500); all = every one. Or a list: perturb=[hip_narrow,fps_15].
perturb: null
perturb_seed: 0  # the random draws (leg_missing's leg and window, jitter_x2's noise), per clip
source_fps: 30   # the input's frame rate: fps_* resample from it, leg_missing's 1 s is this many frames

