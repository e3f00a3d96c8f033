"""Frame labels from the motion itself, at 30 fps, and the checks made before labelling.

Rules (per frame; t = 1/30 s; "within +-w" means at every frame of the centred window):
- speed: |horizontal pelvis velocity| averaged over a centred 0.5 s window (the pelvis is the
  midpoint of the hip joints); facing: the horizontal normal of the hip line.
- **walking**: 0.35 < speed < 2.5 m/s, the velocity within 60 deg of facing (backward and
  sideways steps are not labelled), and a swing foot: some ankle moves faster than
  max(0.6 m/s, 1.2 x speed) within +-0.5 s.
- **standing**: speed < 0.15 m/s and both feet planted: no ankle faster than 0.3 m/s within
  +-0.25 s (a step about, a pivot, is not standing).
- both need an upright body within +-0.5 s: eye height above the lower ankle at least 0.88 of the
  recording's 90th percentile of it (not bending over or sitting), trunk (hip midpoint to shoulder
  midpoint) within 30 deg of vertical.
- glitches (``glitches``) and the 0.1 s around them are not labelled; runs of one label shorter
  than 0.3 s are dropped. Everything else (slow shuffles, starts and stops between the two
  speeds, turns on the spot) is unlabelled (-1): the generator films labelled runs only.
"""

from __future__ import annotations

import numpy as np

FPS = 30.0
UNLABELLED, STANDING, WALKING = -1, 0, 1
MAX_JOINT_SPEED = 8.0  # m/s: no joint of a walking or standing person moves this fast


def resample(points: np.ndarray, fps: float, out_fps: float = FPS) -> np.ndarray:
    """(T, K, 3) at ``fps`` -> (T', K, 3) at ``out_fps`` over the same time span, linearly.

    >>> resample(np.arange(5.0).reshape(5, 1, 1) * [1, 1, 1], 4.0, 2.0)[:, 0, 0].tolist()
    [0.0, 2.0, 4.0]
    """
    t = np.arange(len(points)) / fps
    tq = np.arange(0.0, t[-1] + 1e-9, 1.0 / out_fps)
    flat = points.reshape(len(points), -1)
    out = np.stack([np.interp(tq, t, flat[:, k]) for k in range(flat.shape[1])], 1)
    return out.reshape((len(tq),) + points.shape[1:])


def glitches(points: np.ndarray, fps: float) -> np.ndarray:
    """(T,) bool: frames where some joint jumps faster than MAX_JOINT_SPEED (a marker swap or a
    flipped joint in optical mocap), widened by 0.1 s either side.

    >>> p = np.zeros((20, 2, 3)); p[10:, 1, 0] = 1.0  # a 1 m jump in one frame at 30 fps
    >>> np.flatnonzero(glitches(p, 30.0)).tolist()
    [6, 7, 8, 9, 10, 11, 12, 13]
    """
    v = np.linalg.norm(np.diff(points, axis=0), axis=-1).max(1) * fps
    bad = np.zeros(len(points), bool)
    bad[1:] |= v > MAX_JOINT_SPEED
    bad[:-1] |= v > MAX_JOINT_SPEED
    return window_any(bad, int(round(0.1 * fps)))


def window_any(x: np.ndarray, half: int) -> np.ndarray:
    """True where x is True anywhere within +-half frames."""
    c = np.r_[0, np.cumsum(x.astype(np.int64))]
    i = np.arange(len(x))
    return c[np.minimum(i + half + 1, len(x))] - c[np.maximum(i - half, 0)] > 0


def window_max(x: np.ndarray, half: int) -> np.ndarray:
    """The maximum of x within +-half frames."""
    pad = np.pad(x, half, mode="edge")
    return np.lib.stride_tricks.sliding_window_view(pad, 2 * half + 1).max(1)


def centred_mean(x: np.ndarray, half: int) -> np.ndarray:
    pad = np.pad(x, ((half, half),) + ((0, 0),) * (x.ndim - 1), mode="edge")
    c = np.concatenate([np.zeros((1,) + x.shape[1:]), np.cumsum(pad, 0)])
    return (c[2 * half + 1:] - c[:-(2 * half + 1)]) / (2 * half + 1)


def drop_short_runs(lab: np.ndarray, min_len: int) -> np.ndarray:
    """Runs of one label shorter than min_len frames become UNLABELLED.

    >>> drop_short_runs(np.array([1, 1, 1, 0, 1, 1, 1]), 2).tolist()
    [1, 1, 1, -1, 1, 1, 1]
    """
    out = lab.copy()
    cuts = np.flatnonzero(np.diff(lab)) + 1
    for a, b in zip(np.r_[0, cuts], np.r_[cuts, len(lab)]):
        if b - a < min_len:
            out[a:b] = UNLABELLED
    return out


def frame_labels(points: np.ndarray, bad: np.ndarray | None = None, fps: float = FPS) -> np.ndarray:
    """(T,) int8 labels (WALKING, STANDING, UNLABELLED) of (T, 19, 3) points at ``fps``."""
    T = len(points)
    h = lambda s: max(1, int(round(s * fps)))  # noqa: E731 half window in frames
    pelvis = points[:, 11:13].mean(1)
    vel = centred_mean(np.gradient(pelvis[:, :2], axis=0) * fps, h(0.25))
    speed = np.linalg.norm(vel, axis=1)
    side = points[:, 11, :2] - points[:, 12, :2]
    facing = np.stack([side[:, 1], -side[:, 0]], 1)
    cos = (facing * vel).sum(1) / np.maximum(np.linalg.norm(facing, axis=1) * speed, 1e-9)
    ankle = np.linalg.norm(np.gradient(points[:, 15:17, :2], axis=0), axis=-1).max(1) * fps
    swing = window_max(ankle, h(0.5)) > np.maximum(0.6, 1.2 * speed)
    planted = window_max(ankle, h(0.25)) <= 0.3
    eye = points[:, 1:3, 2].mean(1) - points[:, 15:17, 2].min(1)
    trunk = points[:, 5:7].mean(1) - pelvis
    tilt = np.degrees(np.arccos(np.clip(trunk[:, 2] / np.linalg.norm(trunk, axis=1), -1, 1)))
    upright = (eye >= 0.88 * np.percentile(eye, 90)) & (tilt < 30)
    upright = ~window_any(~upright, h(0.5))
    lab = np.full(T, UNLABELLED, np.int8)
    lab[upright & (speed > 0.35) & (speed < 2.5) & (cos > np.cos(np.radians(60))) & swing] = WALKING
    lab[upright & (speed < 0.15) & planted] = STANDING
    if bad is not None:
        lab[bad] = UNLABELLED
    return drop_short_runs(lab, int(round(0.3 * fps)))
