# python -m pedstate.ensemble 'members=[<run 1>/checkpoints/<best>.ckpt,<run 2>/...]' output=<ensemble>.ckpt
# One checkpoint whose P(walking) is that of the members' mean logit (pedstate.model.ensemble): runs of
# one recipe with different seeds. It loads, predicts, evaluates, calibrates and exports like any other.
defaults:
  - _self_
  - paths: default
  - hydra: default

task_name: ensemble
members: ???
output: ???
