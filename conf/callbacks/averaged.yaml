# The default callbacks, and the weights validated, checkpointed, tested and exported are an
# exponential moving average of the trained ones (Lightning's EMAWeightAveraging; AveragedWeights
# makes trainer.test score them too). Decay 0.998 is a time constant of ~500 updates, about 10
# epochs of the default run. From one epoch to the next a single network's calls on people seen
# head-on or from behind swing widely; the average does not (docs/synthetic.md).
# `callbacks=averaged`; the shipped model is trained with it.
defaults:
  - default

weight_averaging:
  _target_: pedstate.training.callbacks.AveragedWeights
  decay: 0.998
