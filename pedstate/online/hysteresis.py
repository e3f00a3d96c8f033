"""From walking probabilities to a state that does not flicker: hysteresis.

A single threshold turns every wobble of p_walking around it into a state change. With two
thresholds a track turns "walking" only once p_walking reaches ``enter`` and back to
"standing" only once it falls below ``leave``; in between it keeps its state. A track's first
frame takes the plain threshold midway between the two. Causal: frame t depends on frames <= t.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Hysteresis:
    """Two-threshold state of walking probabilities.

    Example:
        >>> h = Hysteresis(enter=0.7, leave=0.3)
        >>> h.track(np.array([0.2, 0.6, 0.8, 0.5, 0.4, 0.2, 0.5])).astype(int).tolist()
        [0, 0, 1, 1, 1, 0, 0]
        >>> h.step(np.array([True, False]), np.array([0.4, 0.4])).tolist()  # many tracks, one frame
        [True, False]
        >>> h.step(np.array([True, True]), np.array([0.4, 0.4]), new=np.array([False, True])).tolist()
        [True, False]
    """

    enter: float = 0.5
    leave: float = 0.5

    def __post_init__(self):
        if not 0.0 <= self.leave <= self.enter <= 1.0:
            raise ValueError(f"hysteresis needs 0 <= leave <= enter <= 1, got enter={self.enter}, leave={self.leave}")

    @property
    def start(self) -> float:
        return 0.5 * (self.enter + self.leave)

    def step(self, walking: np.ndarray | None, p: np.ndarray, new: np.ndarray | None = None) -> np.ndarray:
        """States after one frame: ``walking`` (N,) bool the states before (None: all tracks new),
        p (N,), ``new`` (N,) bool the tracks that start now (they have no state to keep)."""
        p = np.asarray(p)
        if walking is None:
            return p >= self.start
        kept = walking if new is None else np.where(new, p >= self.start, walking)
        return np.where(p >= self.enter, True, np.where(p < self.leave, False, kept))

    def track(self, p: np.ndarray) -> np.ndarray:
        """(T,) walking probabilities of one track -> (T,) bool walking, vectorised."""
        p = np.asarray(p)
        if len(p) == 0:
            return np.zeros(0, bool)
        # 1 / 0 where a threshold decides, -1 where the state carries over; carry the last decision.
        decided = np.where(p >= self.enter, 1, np.where(p < self.leave, 0, -1))
        decided[0] = int(p[0] >= self.start) if decided[0] < 0 else decided[0]
        last = np.maximum.accumulate(np.where(decided >= 0, np.arange(len(p)), 0))
        return decided[last] == 1
