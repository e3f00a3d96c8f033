"""Batches -> walking logits: the recurrent motion-state classifier, and its rebuilding from a
checkpoint (``checkpoint.load_checkpoint``)."""

from pedstate.model.net import MotionStateNet, NetConfig

__all__ = ["MotionStateNet", "NetConfig"]
