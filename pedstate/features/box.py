"""Features of the bounding-box track alone: the tracking-only baseline needs no pose.

Leg swing makes the box width oscillate at the step frequency, and walking moves the box
against the background; both are read causally so the online estimator can use them.
"""

from __future__ import annotations

import numpy as np

EMA = 0.1  # smoothing weight of the running aspect-ratio mean (~10 frames, one stride)


def box_features(boxes: np.ndarray) -> np.ndarray:
    """(T, 4) xyxy boxes -> (T, 5): centre velocity x, y / h, d log h, aspect, aspect - its EMA."""
    w = np.maximum(boxes[:, 2] - boxes[:, 0], 1.0)
    h = np.maximum(boxes[:, 3] - boxes[:, 1], 1.0)
    cx, cy = 0.5 * (boxes[:, 0] + boxes[:, 2]), 0.5 * (boxes[:, 1] + boxes[:, 3])
    vel = np.zeros((len(boxes), 3), np.float32)
    vel[1:, 0] = np.diff(cx) / h[1:]
    vel[1:, 1] = np.diff(cy) / h[1:]
    vel[1:, 2] = np.diff(np.log(h))
    aspect = w / h
    return np.column_stack([vel, aspect, aspect - ema(aspect, EMA)]).astype(np.float32)


def ema(x: np.ndarray, alpha: float, block: int = 200) -> np.ndarray:
    """Causal exponential moving average y_t = (1-a) y_{t-1} + a x_t, y_0 = x_0.

    Closed form per block: y_{s+k} = (1-a)^k [(1-a) y_{s-1} + sum_j a x_{s+j} / (1-a)^j];
    blocks keep (1-a)^-j within float64 range on long tracks.
    """
    x = np.asarray(x, np.float64)
    out = np.empty_like(x)
    for s in range(0, len(x), block):
        chunk = x[s : s + block]
        d = (1 - alpha) ** np.arange(len(chunk))
        w = np.full(len(chunk), alpha)
        start = (1 - alpha) * out[s - 1] if s else 0.0
        if not s:
            w[0] = 1.0
        out[s : s + block] = (start + np.cumsum(w * chunk / d)) * d
    return out.astype(np.float32)


class BoxStream:
    """The same features one frame at a time for N tracks, for the online estimator.

    ``step(boxes (N, 4), new (N,) bool)`` returns (N, 5) equal to ``box_features`` on each
    track's boxes so far; rows flagged ``new`` start a track (no previous frame).

    Example:
        >>> boxes = np.array([[0, 0, 10, 30], [1, 0, 12, 31], [2, 1, 12, 32]], np.float32)
        >>> s = BoxStream(1)
        >>> rows = [s.step(b[None], np.array([t == 0])) for t, b in enumerate(boxes)]
        >>> bool(np.allclose(np.concatenate(rows), box_features(boxes), atol=1e-6))
        True
    """

    def __init__(self, n: int):
        self.prev = np.zeros((n, 3), np.float64)  # cx, cy, log h of the previous frame
        self.ema = np.zeros(n, np.float64)

    def resize(self, n: int) -> None:
        """Grow the state to n slots (new slots are flagged ``new`` on their first step)."""
        if n > len(self.ema):
            self.prev = np.concatenate([self.prev, np.zeros((n - len(self.ema), 3))])
            self.ema = np.concatenate([self.ema, np.zeros(n - len(self.ema))])

    def step(self, boxes: np.ndarray, new: np.ndarray, slots: np.ndarray | None = None) -> np.ndarray:
        idx = np.arange(len(boxes)) if slots is None else slots
        boxes = boxes.astype(np.float64)
        w = np.maximum(boxes[:, 2] - boxes[:, 0], 1.0)
        h = np.maximum(boxes[:, 3] - boxes[:, 1], 1.0)
        cur = np.column_stack([0.5 * (boxes[:, 0] + boxes[:, 2]), 0.5 * (boxes[:, 1] + boxes[:, 3]), np.log(h)])
        vel = cur - self.prev[idx]
        vel[:, :2] /= h[:, None]
        vel[new] = 0.0
        aspect = w / h
        ema = np.where(new, aspect, (1 - EMA) * self.ema[idx] + EMA * aspect)
        self.prev[idx], self.ema[idx] = cur, ema
        return np.column_stack([vel, aspect, aspect - ema]).astype(np.float32)
