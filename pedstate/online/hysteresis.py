"""From walking probabilities to a state that does not flicker: hysteresis.

A single threshold turns every wobble of p_walking around it into a state change. With two
thresholds a track turns "walking" only once p_walking reaches ``enter`` and back to
"standing" only once it falls below ``leave``; in between it keeps its state. A track's first
frame takes the plain threshold midway between the two. Causal: frame t depends on frames <= t.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from pedstate.errors import InputError

EXAMPLE = "e.g. threshold=0.5 or hysteresis={enter:0.8,leave:0.2}"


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


def state_rule(threshold, hysteresis=None) -> Hysteresis:
    """The states a config asks for, checked: the ``hysteresis`` band ({enter, leave}) where one is
    given, else the plain ``threshold`` (a band of width 0). The one place a config's state rule
    is built (predict's state column, evaluate's scored band); a bad value is an InputError
    naming its key.

    >>> state_rule(0.5), state_rule(0.5, {"enter": 0.8, "leave": 0.2}).leave
    (Hysteresis(enter=0.5, leave=0.5), 0.2)
    """
    key, values = ("hysteresis", hysteresis) if hysteresis else ("threshold", {"enter": threshold, "leave": threshold})
    numbers = all(type(v) in (int, float) for v in values.values()) if isinstance(values, Mapping) else False
    if not (isinstance(values, Mapping) and set(values) == {"enter", "leave"} and numbers):  # no strings, no booleans
        given = values if key == "hysteresis" else threshold
        raise InputError("config", key, f"must be a number in [0, 1] ({{enter: ..., leave: ...}} for hysteresis), "
                         f"got {given!r}", EXAMPLE)
    try:
        return Hysteresis(**dict(values))
    except (TypeError, ValueError) as err:
        raise InputError("config", key, str(err), EXAMPLE) from None


def scored_band(threshold, hysteresis=None) -> Hysteresis | None:
    """The band evaluate scores beside the plain threshold: ``state_rule``'s where a band is
    given, None without one.

    >>> scored_band(0.5) is None, scored_band(0.5, {"enter": 0.7, "leave": 0.3}).enter
    (True, 0.7)
    """
    return state_rule(threshold, hysteresis) if hysteresis else None
