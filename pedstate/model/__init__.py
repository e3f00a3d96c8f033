"""Stage 5: the recurrent motion-state classifier."""

from pedstate.model.net import MotionStateNet, NetConfig

__all__ = ["MotionStateNet", "NetConfig"]
