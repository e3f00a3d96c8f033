"""Micro-motion features from 2D keypoints (paper section II-B), vectorised over time.

Every function takes keypoints (T, 17, 3) and returns finite float32 arrays (T, d): a
feature that needs a missing joint is 0, and every normaliser has a floor, so occlusion,
side views (hip width -> 0) and single frames never produce NaN.
"""

from __future__ import annotations

import numpy as np

from pedstate.tracks.keypoints import J

LIMB_JOINTS = [J[n] for n in ("l_elbow", "r_elbow", "l_wrist", "r_wrist", "l_hip", "r_hip",
                               "l_knee", "r_knee", "l_ankle", "r_ankle")]
# Left/right pairs whose separation is the gait signal: ankles, knees, wrists, elbows.
PAIRS = [(J["l_ankle"], J["r_ankle"]), (J["l_knee"], J["r_knee"]),
         (J["l_wrist"], J["r_wrist"]), (J["l_elbow"], J["r_elbow"])]
# Limb segments (upper arms, forearms, thighs, shanks), left then right.
SEGMENTS = [(J["l_shoulder"], J["l_elbow"]), (J["l_elbow"], J["l_wrist"]),
            (J["l_hip"], J["l_knee"]), (J["l_knee"], J["l_ankle"]),
            (J["r_shoulder"], J["r_elbow"]), (J["r_elbow"], J["r_wrist"]),
            (J["r_hip"], J["r_knee"]), (J["r_knee"], J["r_ankle"])]
# Cross-limb point pairs: a wrist/ankle to the opposite elbow/knee.
CROSS = [(J["r_wrist"], J["l_elbow"]), (J["l_wrist"], J["r_elbow"]),
         (J["r_ankle"], J["l_knee"]), (J["l_ankle"], J["r_knee"])]
HIP_FLOOR = 0.1  # hip width floor as a fraction of H: side views stay finite and on scale
MIN_HEIGHT = 1.0  # pixels


def valid_joints(kp: np.ndarray, conf_threshold: float) -> np.ndarray:
    return kp[..., 2] >= conf_threshold


# Speed: the features are computed joint-major (``*_rows``): x, y, valid as (17, T) C-contiguous
# rows in, (d, T) rows out, so NumPy's loops run along time instead of over 2-long coordinate
# axes, and joint gathers are row copies. ``extract_many`` transposes once per block of tracks
# and stays joint-major to the end; ``angles`` is the one frame-major (T, d) form.
def planar(kp: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(T, 17, 3) keypoints -> x, y, confidence, each (17, T) C-contiguous."""
    return tuple(np.ascontiguousarray(kp[..., c].T) for c in range(3))


def _rows(kp: np.ndarray, valid: np.ndarray):
    x, y, _ = planar(kp)
    return x, y, np.ascontiguousarray(valid.T)


def rows_to_frames(x: np.ndarray) -> np.ndarray:
    """(d, T) joint-major -> (T, d) C-contiguous."""
    return np.ascontiguousarray(x.T)


def pose_height_rows(y, v):
    """H: height of the box spanned by the valid keypoints, (T,), floored at 1 px."""
    top = np.where(v, y, np.inf).min(axis=0)
    bottom = np.where(v, y, -np.inf).max(axis=0)
    h = np.where(np.count_nonzero(v, axis=0) >= 2, bottom - top, 0.0)
    return np.maximum(h, MIN_HEIGHT).astype(np.float32)


def position_rows(x, y, v, H):
    """Arm and leg joints relative to the neck (the shoulders' midpoint: COCO-17 has no neck
    joint), divided by H: (20, T), rows x, y per joint."""
    ls, rs = J["l_shoulder"], J["r_shoulder"]
    keep = v[LIMB_JOINTS] & (v[ls] & v[rs])
    out = np.empty((len(LIMB_JOINTS), 2, x.shape[1]), np.float32)  # rows x0, y0, x1, y1, ...
    for c, p in enumerate((x, y)):
        np.divide(p[LIMB_JOINTS] - 0.5 * (p[ls] + p[rs]), H, out=out[:, c])
        out[:, c] *= keep
    return out.reshape(2 * len(LIMB_JOINTS), x.shape[1])


def distance_rows(x, y, v, H):
    """Left/right separations |d| / hip width, dx / H, dy / H per pair (12, T), and validity."""
    a, b = np.array(PAIRS).T
    dx, dy = x[a] - x[b], y[a] - y[b]
    lh, rh = J["l_hip"], J["r_hip"]
    hx, hy = x[lh] - x[rh], y[lh] - y[rh]
    hip_w = np.maximum(np.where(v[lh] & v[rh], np.sqrt(hx * hx + hy * hy), 0.0), HIP_FLOOR * H)
    out = np.concatenate([np.sqrt(dx * dx + dy * dy) / hip_w, dx / H, dy / H])
    ok = np.tile(v[a] & v[b], (3, 1))
    out *= ok
    return out.astype(np.float32, copy=False), ok


def angles(kp: np.ndarray, valid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Raw angles (T, 16) in radians and their validity (T, 16).

    8 segment angles to the horizontal, 4 left-right differences (upper arm, forearm,
    thigh, shank), 4 cross-limb point-pair angles. Image y points down, so angles are
    taken with -dy to keep the usual counter-clockwise sense.
    """
    ang, ok = angles_rows(*_rows(kp, valid))
    return rows_to_frames(ang), rows_to_frames(ok)


def angles_rows(x, y, v):
    def seg(pairs):
        a, b = np.array(pairs).T
        return np.arctan2(-(y[b] - y[a]), x[b] - x[a]), v[a] & v[b]

    s, s_ok = seg(SEGMENTS)
    c, c_ok = seg(CROSS)
    ang = np.concatenate([s, wrap(s[:4] - s[4:]), c])
    ok = np.concatenate([s_ok, s_ok[:4] & s_ok[4:], c_ok])
    return np.where(ok, ang, 0.0), ok


def encode_angles(ang: np.ndarray, ok: np.ndarray, axis: int = 1) -> np.ndarray:
    """sin/cos so nothing jumps at +-pi; a missing angle is (0, 0), not a real direction."""
    keep = ok.astype(ang.dtype)  # a float mask multiplies 3x faster than a bool one, same result
    return np.concatenate([np.sin(ang) * keep, np.cos(ang) * keep], axis=axis).astype(np.float32, copy=False)


def wrap(a: np.ndarray) -> np.ndarray:
    """(a + pi) mod 2pi - pi, bit for bit as ``%`` computes it, 3-10x faster.

    ``%`` is fmod plus a sign fix; for r = a + pi in [-2pi, 4pi) (differences of two
    angles always are) fmod is an exact subtraction of 2pi (Sterbenz), so two masked
    subtractions give the same bits without calling fmod.
    """
    pi, two_pi = np.asarray(np.pi, a.dtype), np.asarray(2 * np.pi, a.dtype)
    r = np.asarray(a + pi)
    if r.size and not (r.min() >= -two_pi and r.max() < 2 * two_pi):
        r = np.fmod(r, two_pi)
    else:
        np.subtract(r, two_pi, out=r, where=r >= two_pi)
    np.add(r, two_pi, out=r, where=r < 0)
    return r - pi


def time_diff(x: np.ndarray, ok: np.ndarray | None = None, angular: bool = False, axis: int = 0,
              first: np.ndarray | None = None) -> np.ndarray:
    """Causal first difference x_t - x_{t-1} along ``axis``; 0 at t=0 and where either end is missing.

    ``first`` (T,) bool marks steps that start a new track when x holds tracks end to end.
    """
    x = np.moveaxis(x, axis, 0)
    d = np.zeros_like(x)
    d[1:] = x[1:] - x[:-1]
    if angular:
        d = wrap(d)
    if ok is not None or first is not None:
        ok = np.moveaxis(ok, axis, 0) if ok is not None else np.ones(x.shape, bool)
        both = np.zeros_like(ok)
        both[1:] = ok[1:] & ok[:-1]
        if first is not None:
            both[first] = False
        d *= both
    return np.moveaxis(d.astype(np.float32, copy=False), 0, axis)
