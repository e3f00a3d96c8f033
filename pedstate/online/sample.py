"""Generated walking figures for N tracks: what the benchmark times and the export's self-check streams."""

from __future__ import annotations

import numpy as np


def walking_poses(n: int, T: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """(T, n, 17, 3) keypoints of n swinging figures (10% of joints missing) and (T, n, 4) boxes."""
    rng = np.random.default_rng(seed)
    base = rng.uniform(-0.3, 0.3, (17, 2)) + np.linspace(0, 1.7, 17)[:, None] * [0, 1]
    phase = np.sin(2 * np.pi * np.arange(T)[:, None, None] / 30 + rng.uniform(0, 6, (1, n, 1)))
    xy = base + 0.1 * phase[..., None] * rng.normal(size=(17, 1))
    xy = xy * rng.uniform(50, 300, (1, n, 1, 1)) + rng.uniform(0, 1500, (1, n, 1, 2))
    conf = np.where(rng.random((T, n, 17, 1)) < 0.1, 0.0, 0.9)
    kp = np.concatenate([xy, conf], axis=-1).astype(np.float32)
    boxes = np.concatenate([xy.min(2), xy.max(2)], axis=-1).astype(np.float32)
    return kp, boxes
