# python -m pedstate.train [group=option ...] [key=value ...]
defaults:
  - _self_
  - paths: default
  - data: default
  - motion: mixed  # how generated pedestrians move: procedural | library | mixed (4 in 5 recorded)
  - loader: default
  - augment: none
  - features: all
  - model: gru
  - optimizer: adam
  - scheduler: step
  - module: default
  - trainer: cpu
  - logger: tensorboard
  - callbacks: default
  - hydra: default
  - experiment: null
  # Sweeps live in sweeps/ (python -m pedstate.train -m sweep=ablation [preset=quick]).
  - sweep: null
  - preset: null

task_name: train
seed: 0
# Continue a stopped run in its own directory, with its own config: resume=<run dir>.
# Overrides given beside it (e.g. trainer.max_epochs=100) apply on top.
resume: null
# Start from a checkpoint's weights, optimizer and loop state (Lightning's ckpt_path).
ckpt_path: null
# Start a new run from a checkpoint's network weights only (same features and model settings),
# e.g. pretrained on the generated data, fine-tuned on JAAD; optimizer and epochs start afresh.
init_weights: null
# Score the best checkpoint on the test subset when training ends.
test: true
# Fit the best checkpoint's temperature (calibrated P(walking)) on the validation frames after
# training, before it is tested (pedstate.evaluation.calibrate).
calibrate: true
# What a sweeper optimises (returned by the job).
objective: val/balanced_accuracy
# Draw plots and extra test metrics into the run dir (and TensorBoard) when training ends.
plots: true

# sweeps/ holds the sweep and preset groups: the one beside conf/ (from any cwd), or wherever
# PEDSTATE_SWEEPS points.
hydra:
  searchpath:
    - file://${sweeps_dir:}
