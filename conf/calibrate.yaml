# python -m pedstate.calibrate [ckpt_path=<checkpoint>] output=<calibrated checkpoint> [data=default|jaad ...]
# Fits the network's temperature (calibrated P(walking)) on the validation subset of the data by
# NLL and writes the checkpoint with it to `output` (output=<ckpt_path> replaces it in place);
# ECE before and after, on the fitted frames and on the test subset, go to the log and to this
# run's metrics.json (outputs/calibrate/runs/...). Export it again to carry it to model.onnx.
defaults:
  - _self_
  - paths: default
  # null: the data of the checkpoint's training run (<run dir>/config.yaml, or the config.yaml
  # beside the checkpoint, as the shipped model has it); or data=default|jaad.
  - data: null
  - motion: mixed  # with data=default: how its pedestrians move, as in training (conf/train.yaml)
  - hydra: default

task_name: calibrate
ckpt_path: null  # null: the shipped model's checkpoint (pedstate.pretrained)
output: ???
subset: val      # fitted on these frames; never the test subset
# Also fit on a copy of each of those tracks with another build and noisier keypoints
# (pedstate.evaluation.calibrate.drifted): P(walking) for cameras, bodies and pose estimators
# unlike the training data's. false: the subset's own frames alone, as training fits it.
drift: true
seed: 0          # the copies' random draws
report_on: [test]  # subsets scored before and after too (not fitted on), where the data has them
batch_size: 64
