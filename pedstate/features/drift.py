"""The ``drift`` group: how fast a pedestrian moves across the image, less what the car's own
forward motion explains.

A crossing walker moves ~0.5-1 body lengths a second sideways; a stander does not, but from a
car driving forward every static point flows outward from the image centre at (u - centre) x
d log(scale) / dt. The residual (image velocity minus that flow, per body length) is what the
person adds; turning and pitch are not removed, so this is evidence, not a verdict. It needs no
legs: a walker whose two legs a pose estimator draws on one still drifts.

The body centre is the midpoint of the neck and the lower ankle, the segment whose length is the
``scale`` group's. Per frame, causal, (T, 6): x and y residual over the last 2, 8 and 30 frames
(per second, clipped to +-3), carried forward where the body is not seen; 0 before it is.
"""

from __future__ import annotations

import numpy as np

from pedstate.features.scale import ANKLES, FPS, LAGS, LIMIT, SHOULDERS

DIM = 2 * len(LAGS)
HORIZON = 9 / 32  # image centre height / width (16:9 frames)


def body_centre(kp: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """(N, 17, 3), (N, 17) -> (N, 3) [x, y, log length] of the neck-to-lower-ankle segment, NaN
    where the shoulders or both ankles are not seen."""
    kp = kp.astype(np.float64)
    neck = 0.5 * (kp[:, SHOULDERS[0], :2] + kp[:, SHOULDERS[1], :2])
    ank_ok = valid[:, ANKLES]
    ank_y = np.where(ank_ok, kp[:, ANKLES, 1], -np.inf)
    lower = np.take_along_axis(kp[:, ANKLES, :2], ank_y.argmax(1)[:, None, None], 1)[:, 0]
    length = np.hypot(*(lower - neck).T)
    ok = valid[:, SHOULDERS].all(axis=1) & ank_ok.any(axis=1) & (length >= 1.0)
    s = np.column_stack([0.5 * (neck + lower), np.log(np.maximum(length, 1.0))])
    return np.where(ok[:, None], s, np.nan)


def _residual(now: np.ndarray, back: np.ndarray, span: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """(N, 3) signals now and ``span`` frames back -> (N, 2) residual image velocity per body length a second."""
    span = np.maximum(span, 1)[:, None]
    v = (now[:, :2] - back[:, :2]) / span
    flow = (now[:, :2] - centre) * ((now[:, 2:3] - back[:, 2:3]) / span)
    r = np.clip((v - flow) / np.exp(now[:, 2:3]) * FPS, -LIMIT, LIMIT)
    return np.where(np.isfinite(r), r, 0.0).astype(np.float32)


def drift_features(kp: np.ndarray, valid: np.ndarray, image_width: float = 1920.0) -> np.ndarray:
    """(T, 17, 3) keypoints and (T, 17) validity of one track -> (T, 6) float32."""
    s = body_centre(kp, valid)
    T = len(s)
    seen = np.where(np.isfinite(s[:, 0]), np.arange(T), -1)
    last = np.maximum.accumulate(seen) if T else seen  # causal forward fill
    filled = np.where((last >= 0)[:, None], s[np.maximum(last, 0)], np.nan)
    centre = np.array([0.5 * image_width, HORIZON * image_width])
    t = np.arange(T)
    out = np.zeros((T, DIM), np.float32)
    for k, lag in enumerate(LAGS):
        back = np.maximum(t - lag, 0)
        out[:, 2 * k:2 * k + 2] = _residual(filled, filled[back], t - back, centre)
    return out


class DriftStream:
    """``drift_features`` one frame at a time for slots of tracks."""

    def __init__(self, capacity: int = 0, image_width: float = 1920.0):
        self.hist = np.full((0, max(LAGS) + 1, 3), np.nan)
        self.seen = np.zeros(0, np.int64)
        self.centre = np.array([0.5 * image_width, HORIZON * image_width])
        self.resize(capacity)

    def resize(self, n: int) -> None:
        if n > len(self.seen):
            self.hist = np.concatenate([self.hist, np.full((n - len(self.hist), *self.hist.shape[1:]), np.nan)])
            self.seen = np.concatenate([self.seen, np.zeros(n - len(self.seen), np.int64)])

    def step(self, kp: np.ndarray, valid: np.ndarray, new: np.ndarray, slots: np.ndarray) -> np.ndarray:
        """kp (N, 17, 3), valid (N, 17), new (N,) bool, slots (N,) -> (N, 6) float32."""
        s = body_centre(kp, valid)
        n, L = len(slots), self.hist.shape[1]
        rows = np.arange(n)
        seen = np.where(new, 0, self.seen[slots])
        hist = self.hist[slots]
        hist[new] = np.nan
        prev = hist[rows, (seen - 1) % L]
        now = np.where(np.isfinite(s[:, :1]), s, prev)
        hist[rows, seen % L] = now
        out = np.zeros((n, DIM), np.float32)
        for k, lag in enumerate(LAGS):
            span = np.minimum(seen, lag)
            out[:, 2 * k:2 * k + 2] = _residual(now, hist[rows, (seen - span) % L], span, self.centre)
        self.hist[slots], self.seen[slots] = hist, seen + 1
        return out
