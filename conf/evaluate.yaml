# python -m pedstate.evaluate ckpt_path=<run dir>/checkpoints/<best>.ckpt [data=jaad data.root=...]
# Re-runs the test protocol on a checkpoint: every frame of every test track predicted once,
# causally; metrics.json and plots/ in this run's own directory (outputs/evaluate/runs/...).
defaults:
  - _self_
  - paths: default
  # null: the data of the checkpoint's training run (<run dir>/config.yaml); or data=default|jaad.
  - data: null
  - hydra: default

task_name: evaluate
ckpt_path: ???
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
