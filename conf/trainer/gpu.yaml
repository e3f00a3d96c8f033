# One GPU: python -m pedstate.train trainer=gpu
defaults:
  - default

accelerator: gpu
devices: 1
# Full precision by default: this GRU (hidden 64) is launch-bound, not FLOP-bound, so autocast
# buys little, and bf16 cuDNN RNNs need cuDNN >= 9.13. For wider models: trainer.precision=16-mixed
# (fp16 autocast; Lightning scales the loss) or bf16-mixed on Ampere+ with a recent cuDNN.
precision: 32-true
