"""A track as the viewer draws it (no drawing library needed to build one)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class TrackView:
    """One track as drawn: per frame (T,) its keypoints (T, 17, 3) in the source's pixels,
    p_walking (NaN: no prediction), the state (walking True) and optionally the labels (1
    walking, 0 standing, -1 none)."""

    track_id: str
    frames: np.ndarray
    keypoints: np.ndarray
    p_walking: np.ndarray
    walking: np.ndarray
    labels: np.ndarray | None = None

    def at(self, frame: int) -> int | None:
        """The row of ``frame``, None where the track has no detection there."""
        i = int(np.searchsorted(self.frames, frame))
        return i if i < len(self.frames) and self.frames[i] == frame else None
