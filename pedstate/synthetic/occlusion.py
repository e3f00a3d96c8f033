"""Occluders between the camera and a pedestrian: parked cars (lower body) and full occlusion.

In JAAD 12% of pedestrian boxes are partly and 8.5% fully occluded (measured on the annotations);
street-side pedestrians are mostly hidden from the hips or knees down by parked cars (a car is
~1.4-1.5 m tall, so at close range it covers the legs and more), and fully hidden for a few
frames when a vehicle passes between them and the camera.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class OcclusionPlan:
    """Per-frame occlusion of one track.

    hidden_frac (T,): fraction of the box height hidden from the bottom (0 = none).
    full (T,) bool: the whole body is hidden.
    """

    hidden_frac: np.ndarray
    full: np.ndarray

    def attribute(self) -> np.ndarray:
        """JAAD occlusion attribute: full, part (>= 25% of the box hidden) or none."""
        out = np.where(self.hidden_frac >= 0.25, "part", "none").astype(object)
        out[self.full] = "full"
        return out


def _interval(rng, T, lo, hi):
    n = int(np.clip(rng.integers(lo, hi + 1), 1, T))
    start = int(rng.integers(0, T - n + 1))
    # an occluder often covers the start or the end of a track (emerging from behind a car)
    r = rng.random()
    if r < 0.25:
        start = 0
    elif r < 0.5:
        start = T - n
    return start, start + n


def sample_occlusion(rng: np.random.Generator, T: int, fps: float, p_part: float = 0.35,
                     p_full: float = 0.25) -> OcclusionPlan:
    hidden = np.zeros(T)
    full = np.zeros(T, dtype=bool)
    if rng.random() < p_part:
        a, b = _interval(rng, T, int(0.2 * T), T)
        frac = rng.uniform(0.2, 0.65)
        t = np.arange(b - a) / fps
        # the occluder edge drifts as the viewpoint changes
        hidden[a:b] = np.clip(frac + 0.05 * np.sin(2 * np.pi * t / rng.uniform(3, 10)), 0, 0.9)
    if rng.random() < p_full and T > 20:
        a, b = _interval(rng, T, 3, min(int(1.5 * fps), T // 3))
        full[a:b] = True
        hidden[max(a - 4, 0):a] = np.maximum(hidden[max(a - 4, 0):a], 0.5)
        hidden[b:b + 4] = np.maximum(hidden[b:b + 4], 0.5)
    return OcclusionPlan(hidden, full)
