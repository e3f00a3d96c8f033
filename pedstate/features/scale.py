"""The ``scale`` group: how fast a pedestrian grows or shrinks in the image.

Walking towards or away from the camera changes the distance and so the image scale: a walker
at 10 m approaching at 1.3 m/s grows by ~13% a second, while seen head-on the legs move mostly in
depth and show little in 2D. A moving car changes the scale of standing people too, so this is
evidence to weigh with the limbs' motion, not a verdict.

The scale is the length in the image from the neck (the shoulders' midpoint) to the lower ankle,
the foot on the ground: nearly the body's height, so keypoint noise moves it little, and it does
not follow the arms or the swing leg. It comes from the keypoints, which are the same in
training and at prediction (an annotated box is smoothed by its annotator, a detector's box
jitters). Where it is not seen, its last seen length is carried forward. Per frame, causal,
(T, 3): the mean rate of change of its log over the last 2, 8 and 30 frames (x 30: per second),
over as many frames as the track has so far, clipped to +-3 per second; 0 before it is first seen.

Example:
    >>> kp = np.zeros((40, 17, 3), np.float32)
    >>> kp[:, [5, 6], 1], kp[:, [15, 16], 1] = 0.0, 100 * 1.01 ** np.arange(40)[:, None]  # 1% a frame
    >>> kp[..., 2] = 1.0
    >>> np.round(scale_features(kp, kp[..., 2] > 0.2)[-1], 3)
    array([0.299, 0.299, 0.299], dtype=float32)
"""

from __future__ import annotations

import numpy as np

from pedstate.tracks.keypoints import J

LAGS = (2, 8, 30)
DIM = len(LAGS)
LIMIT = 3.0  # per second: |d log scale / dt| beyond this is a keypoint jump, not motion
FPS = 30.0
SHOULDERS = [J["l_shoulder"], J["r_shoulder"]]
ANKLES = [J["l_ankle"], J["r_ankle"]]


def body_segment(kp: np.ndarray, valid: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(N, 17, 3), (N, 17) -> the neck (N, 2), the lower ankle (the stance foot) (N, 2), the length
    between them in pixels (N,), and whether the shoulders and an ankle are seen (N,) bool; float64."""
    kp = kp.astype(np.float64)
    neck = 0.5 * (kp[:, SHOULDERS[0], :2] + kp[:, SHOULDERS[1], :2])
    ank_ok = valid[:, ANKLES]
    ank_y = np.where(ank_ok, kp[:, ANKLES, 1], -np.inf)
    lower = np.take_along_axis(kp[:, ANKLES, :2], ank_y.argmax(1)[:, None, None], 1)[:, 0]
    length = np.hypot(*(lower - neck).T)
    ok = valid[:, SHOULDERS].all(axis=1) & ank_ok.any(axis=1) & (length >= 1.0)
    return neck, lower, length, ok


def log_body_length(kp: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """(N, 17, 3), (N, 17) -> (N, 1) log length from the neck to the lower ankle in pixels, NaN where
    the shoulders or both ankles are not seen."""
    _, _, length, ok = body_segment(kp, valid)
    return np.where(ok, np.log(np.maximum(length, 1.0)), np.nan)[:, None]


def _rates(now: np.ndarray, back: np.ndarray, span: np.ndarray) -> np.ndarray:
    r = np.clip((now - back) / np.maximum(span, 1) * FPS, -LIMIT, LIMIT)
    return np.where(np.isfinite(r), r, 0.0).astype(np.float32)


def lagged(s: np.ndarray, rates, width: int) -> np.ndarray:
    """(T, C) signal of one track, NaN where not seen -> (T, width x len(LAGS)): ``rates(now, back,
    span)`` of the forward-filled signal over each lag (as far back as the track goes)."""
    T = len(s)
    seen = np.where(np.isfinite(s[:, 0]), np.arange(T), -1)
    last = np.maximum.accumulate(seen) if T else seen  # causal forward fill
    filled = np.where((last >= 0)[:, None], s[np.maximum(last, 0)], np.nan)
    t = np.arange(T)
    out = np.zeros((T, width * len(LAGS)), np.float32)
    for k, lag in enumerate(LAGS):
        back = np.maximum(t - lag, 0)
        out[:, width * k:width * (k + 1)] = rates(filled, filled[back], (t - back)[:, None])
    return out


def scale_features(kp: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """(T, 17, 3) keypoints and (T, 17) validity of one track -> (T, 3) float32."""
    return lagged(log_body_length(kp, valid), _rates, 1)


class LagStream:
    """``lagged`` one frame at a time for slots of tracks: each slot keeps its signal's last
    max(LAGS) + 1 forward-filled values and its frame count."""

    def __init__(self, signal, rates, channels: int, width: int, capacity: int = 0):
        self.signal, self.rates, self.width = signal, rates, width
        self.hist = np.full((0, max(LAGS) + 1, channels), np.nan)
        self.seen = np.zeros(0, np.int64)
        self.resize(capacity)

    def resize(self, n: int) -> None:
        if n > len(self.seen):
            self.hist = np.concatenate([self.hist, np.full((n - len(self.hist), *self.hist.shape[1:]), np.nan)])
            self.seen = np.concatenate([self.seen, np.zeros(n - len(self.seen), np.int64)])

    def step(self, kp: np.ndarray, valid: np.ndarray, new: np.ndarray, slots: np.ndarray) -> np.ndarray:
        """kp (N, 17, 3), valid (N, 17), new (N,) bool, slots (N,) -> (N, width x len(LAGS)) float32."""
        s = self.signal(kp, valid)
        n, L = len(slots), self.hist.shape[1]
        rows = np.arange(n)
        seen = np.where(new, 0, self.seen[slots])
        hist = self.hist[slots]
        hist[new] = np.nan
        prev = hist[rows, (seen - 1) % L]  # NaN for a new track: nothing seen yet
        now = np.where(np.isfinite(s[:, :1]), s, prev)
        hist[rows, seen % L] = now
        out = np.zeros((n, self.width * len(LAGS)), np.float32)
        for k, lag in enumerate(LAGS):
            span = np.minimum(seen, lag)
            out[:, self.width * k:self.width * (k + 1)] = self.rates(now, hist[rows, (seen - span) % L], span[:, None])
        self.hist[slots], self.seen[slots] = hist, seen + 1
        return out


class ScaleStream(LagStream):
    """``scale_features`` one frame at a time for slots of tracks."""

    def __init__(self, capacity: int = 0):
        super().__init__(log_body_length, _rates, 1, 1, capacity)
