"""Features of the bounding-box track alone: the tracking-only baseline needs no pose.

Leg swing makes the box width (and height) oscillate at the step frequency, about 1-2.5 Hz,
i.e. periods of 12-30 frames at 30 fps; the box also moves against the background, but the
image motion is dominated by the ego car, whose state (``Track.ego``) is fed alongside.
Everything is causal and built from sliding-window means over the last few frames, computed
with cumulative sums: the batch path is vectorised over time, and ``BoxStream`` keeps the
same running sums per track, so online and batch features are identical.

Per frame (all motion in units of the box height, so scale does not matter):
  ego      6   one-hot ego-vehicle state (EGO codes, last = unknown)
  motion   3   d cx / h, d cy / h, d log h (this frame)
  smooth   6   the same, averaged over the last 8 and 32 frames
  residual 12  ego-compensated motion r = (d c - (c - image centre) d log h) / h, x and y: a static
               point seen from a car driving forward moves by exactly that expansion; its means
               over 8 and 32 frames, their magnitudes, |mean d c / h| and mean |r| over 32
  shape    2   aspect w / h and its deviation from the last-32-frame mean
  gait    15   log energy over the last 32 frames of 3 band-passes (periods ~4-12, 8-24, 16-48
               frames) of log w, log h, aspect, x and y displacement / h
  age      1   min(frames seen, 32) / 32: how full the windows are
  aspect   9   mean aspect over the last 4, 8, 16, 32, 64 frames and its std over 8, 16, 32, 64:
               legs apart widen the box, so walking raises the mean and the spread of w / h
  edge     2   distance to the nearer image side / h (clipped to 1) and the fraction of the last 16
               frames touching it: a box cut by the image border shrinks for reasons other than gait
  long     8   over the last 64 and 128 frames: mean d cx / h, its magnitude, mean d log h, mean |d cx| / h
  age      2   min(frames seen, 64) / 64 and min(frames seen, 256) / 256
"""

from __future__ import annotations

import numpy as np

from pedstate.tracks.track import EGO

NUM_EGO = len(EGO) + 1  # + unknown
BANDS = ((2, 6), (4, 12), (8, 24))  # band-pass = mean over last a frames - mean over last b frames
SMOOTH = (8, 32)
ENERGY = 32  # window of the band energies
ASPECT_MEAN, ASPECT_STD = (4, 8, 16, 32, 64), (8, 16, 32, 64)
EDGE, EDGE_WINDOW = 0.02, 16  # touching the image side: within 2% of the box height
LONG = (64, 128)
AGES = (32, 64, 256)  # saturation lengths of the age features (the first is the windows' fill)
LEVEL1 = tuple(sorted({w for b in BANDS for w in b} | set(SMOOTH) | {ENERGY, EDGE_WINDOW}
                      | set(ASPECT_MEAN) | set(ASPECT_STD) | set(LONG)))  # windows over the signals
HIST = max(LEVEL1)
DIM = NUM_EGO + 3 + 2 * 3 + 12 + 2 + 5 * len(BANDS) + len(ASPECT_MEAN) + len(ASPECT_STD) + 2 + 4 * len(LONG) + len(AGES)
# vx, vy, vh, log w, log h, aspect, px, py, rx, ry, |rx|, |ry|, aspect^2, |vx|, at image side
NUM_SIGNALS = 15
HORIZON = 9 / 32  # image centre height / width (16:9 frames)


def signals(boxes: np.ndarray, image_width: float) -> tuple[np.ndarray, np.ndarray]:
    """(T, 4) boxes -> (T, 3) [cx, cy, log h] and (T, 4) shape [log w, log h, aspect, side margin / h]."""
    b = boxes.astype(np.float64)
    w = np.maximum(b[:, 2] - b[:, 0], 1.0)
    h = np.maximum(b[:, 3] - b[:, 1], 1.0)
    cur = np.column_stack([0.5 * (b[:, 0] + b[:, 2]), 0.5 * (b[:, 1] + b[:, 3]), np.log(h)])
    margin = np.clip(np.minimum(b[:, 0], image_width - b[:, 2]) / h, 0.0, 1.0)
    return cur, np.column_stack([np.log(w), np.log(h), w / h, margin])


def rows(vel: np.ndarray, shape: np.ndarray, pos: np.ndarray, cur: np.ndarray, image_width: float) -> np.ndarray:
    """(N, NUM_SIGNALS) per-frame signals whose window means the features use."""
    return np.column_stack([vel, shape[:, :3], pos, residual(cur, vel, image_width), shape[:, 2] ** 2,
                            np.abs(vel[:, 0]), shape[:, 3] < EDGE])


def assemble(vel: np.ndarray, shape: np.ndarray, means: dict, energy: np.ndarray,
             ego: np.ndarray, age: np.ndarray) -> np.ndarray:
    """Stack the feature columns from per-frame parts and window means (shared by batch and stream)."""
    onehot = np.zeros((len(ego), NUM_EGO))
    onehot[np.arange(len(ego)), np.where(ego < 0, NUM_EGO - 1, ego)] = 1.0
    aspect = shape[:, 2:3]
    short, long = means[SMOOTH[0]], means[SMOOTH[1]]
    std = [np.sqrt(np.maximum(means[W][:, 12] - means[W][:, 5] ** 2, 0.0) + 1e-6) for W in ASPECT_STD]
    slow = [np.column_stack([means[W][:, 0], np.abs(means[W][:, 0]), means[W][:, 2], means[W][:, 13]]) for W in LONG]
    return np.column_stack([
        onehot, vel, short[:, :3], long[:, :3],
        short[:, 8:10], long[:, 8:10], np.abs(short[:, 8:10]), np.abs(long[:, 8:10]), np.abs(long[:, :2]), long[:, 10:12],
        aspect, aspect - means[ENERGY][:, 5:6],
        np.log(energy + 1e-6), np.minimum(age, ENERGY)[:, None] / ENERGY,
        *[means[W][:, 5] for W in ASPECT_MEAN], *std, shape[:, 3], means[EDGE_WINDOW][:, 14], *slow,
        *[np.minimum(age, A) / A for A in AGES[1:]],
    ]).astype(np.float32)  # fmt: skip


def band_signals(means: dict) -> np.ndarray:
    """(T, 5 * len(BANDS)) band-passes of [log w, log h, aspect, px, py]."""
    return np.column_stack([means[a][:, 3:8] - means[b][:, 3:8] for a, b in BANDS])


def window_means(x: np.ndarray, windows, csum: np.ndarray | None = None) -> dict[int, np.ndarray]:
    """Causal means over the last W rows (fewer at the start) for each W, via cumulative sums."""
    T = len(x)
    c = np.concatenate([np.zeros((1, x.shape[1])), np.cumsum(x, axis=0)]) if csum is None else csum
    t = np.arange(1, T + 1)
    return {W: (c[t] - c[np.maximum(t - W, 0)]) / np.minimum(t, W)[:, None] for W in windows}


def residual(cur: np.ndarray, vel: np.ndarray, image_width: float) -> np.ndarray:
    """(N, 4) ego-compensated motion [rx, ry, |rx|, |ry|] from centres/log h and velocities."""
    centre = np.array([0.5, HORIZON]) * image_width
    r = vel[:, :2] - (cur[:, :2] - centre) * vel[:, 2:3] / np.exp(cur[:, 2:3])
    return np.column_stack([r, np.abs(r)])


def box_features(boxes: np.ndarray, ego: np.ndarray | None = None, image_width: float = 1920.0) -> np.ndarray:
    """(T, 4) xyxy boxes [+ (T,) ego codes, image width] -> (T, DIM) causal box features.

    Example:
        >>> t = np.arange(60)
        >>> boxes = np.column_stack([t, 0 * t, t + 20 + 3 * np.sin(t / 2.4), 0 * t + 60])
        >>> box_features(boxes).shape
        (60, 66)
    """
    T = len(boxes)
    ego = np.full(T, -1) if ego is None else np.asarray(ego)
    cur, shape = signals(boxes, image_width)
    vel = np.zeros((T, 3))
    vel[1:] = np.diff(cur, axis=0)
    vel[1:, :2] /= np.exp(cur[1:, 2:3])
    pos = np.cumsum(vel[:, :2], axis=0)
    means = window_means(rows(vel, shape, pos, cur, image_width), LEVEL1)
    band = band_signals(means)
    energy = window_means(band**2, (ENERGY,))[ENERGY]
    return assemble(vel, shape, means, energy, ego, np.arange(1, T + 1))


class RunningWindows:
    """Streaming ``window_means`` for N slots: running sums plus a ring of the last HIST sums."""

    def __init__(self, n: int, k: int, hist: int):
        self.ring = np.zeros((n, hist + 1, k))
        self.hist = hist

    def resize(self, n: int) -> None:
        if n > len(self.ring):
            self.ring = np.concatenate([self.ring, np.zeros((n - len(self.ring), *self.ring.shape[1:]))])

    def step(self, x: np.ndarray, t: np.ndarray, idx: np.ndarray, windows) -> dict[int, np.ndarray]:
        """x (N, k) is row t (0-based, per slot) of each slot's series; returns each window's means."""
        m = self.hist + 1
        self.ring[idx, t % m] = np.where((t == 0)[:, None], 0.0, self.ring[idx, t % m])  # c[0] = 0
        prev = self.ring[idx, t % m]
        c = prev + x
        self.ring[idx, (t + 1) % m] = c
        out = {}
        for W in windows:
            base = self.ring[idx, np.maximum(t + 1 - W, 0) % m]
            base[t + 1 - W <= 0] = 0.0
            out[W] = (c - base) / np.minimum(t + 1, W)[:, None]
        return out


class BoxStream:
    """The same features one frame at a time for N tracks, for the online estimator.

    ``step(boxes (N, 4), new (N,) bool, slots=None, ego=None)`` returns (N, DIM) equal to
    ``box_features`` on each track's boxes so far; rows flagged ``new`` start a track.

    Example:
        >>> t = np.arange(40)
        >>> boxes = np.column_stack([t, 0 * t, t + 20 + 3 * np.sin(t / 2.4), 0 * t + 60]).astype(np.float32)
        >>> s = BoxStream(1)
        >>> rows = [s.step(b[None], np.array([i == 0])) for i, b in enumerate(boxes)]
        >>> bool(np.allclose(np.concatenate(rows), box_features(boxes), atol=1e-5))
        True
    """

    def __init__(self, n: int, image_width: float = 1920.0):
        self.image_width = image_width
        self.prev = np.zeros((n, 5))  # cx, cy, log h, px, py of the previous frame
        self.t = np.zeros(n, np.int64)  # frames seen
        self.level1 = RunningWindows(n, NUM_SIGNALS, HIST)
        self.level2 = RunningWindows(n, 5 * len(BANDS), ENERGY)

    def resize(self, n: int) -> None:
        """Grow the state to n slots (new slots are flagged ``new`` on their first step)."""
        if n > len(self.t):
            self.prev = np.concatenate([self.prev, np.zeros((n - len(self.t), 5))])
            self.t = np.concatenate([self.t, np.zeros(n - len(self.t), np.int64)])
            self.level1.resize(n), self.level2.resize(n)

    def step(self, boxes: np.ndarray, new: np.ndarray, slots: np.ndarray | None = None,
             ego: np.ndarray | None = None) -> np.ndarray:
        idx = np.arange(len(boxes)) if slots is None else np.asarray(slots)
        new = np.asarray(new, bool)
        ego = np.full(len(idx), -1) if ego is None else np.asarray(ego)
        self.t[idx] = np.where(new, 0, self.t[idx])
        t = self.t[idx]
        cur, shape = signals(boxes, self.image_width)
        vel = cur - self.prev[idx, :3]
        vel[:, :2] /= np.exp(cur[:, 2:3])
        vel[new] = 0.0
        pos = np.where(new[:, None], 0.0, self.prev[idx, 3:]) + vel[:, :2]
        means = self.level1.step(rows(vel, shape, pos, cur, self.image_width), t, idx, LEVEL1)
        band = band_signals(means)
        energy = self.level2.step(band**2, t, idx, (ENERGY,))[ENERGY]
        self.prev[idx] = np.column_stack([cur, pos])
        self.t[idx] = t + 1
        return assemble(vel, shape, means, energy, ego, t + 1)
