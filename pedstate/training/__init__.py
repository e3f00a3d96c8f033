"""Stage 6: the LightningModule that trains and scores the network."""

from pedstate.training.module import MotionStateModule

__all__ = ["MotionStateModule"]
