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


# Speed: the functions below gather the joints they need joint-major, as (k, T) rows, so
# NumPy's inner loops run along time instead of over 2-long coordinate axes (3-4x faster).
def _coords(kp: np.ndarray, joints) -> tuple[np.ndarray, np.ndarray]:
    j = np.asarray(joints)
    return kp[:, j, 0].T, kp[:, j, 1].T


def pose_height(kp: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """H: height of the box spanned by the valid keypoints, (T,), floored at 1 px."""
    y, v = np.ascontiguousarray(kp[..., 1].T), np.ascontiguousarray(valid.T)
    top = np.where(v, y, np.inf).min(axis=0)
    bottom = np.where(v, y, -np.inf).max(axis=0)
    h = np.where(np.count_nonzero(v, axis=0) >= 2, bottom - top, 0.0)
    return np.maximum(h, MIN_HEIGHT).astype(np.float32)


def neck(kp: np.ndarray, valid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Midpoint of the shoulders (COCO-17 has no neck joint) and its validity."""
    ls, rs = J["l_shoulder"], J["r_shoulder"]
    ok = valid[:, ls] & valid[:, rs]
    return 0.5 * (kp[:, ls, :2] + kp[:, rs, :2]), ok


def position(kp: np.ndarray, valid: np.ndarray, H: np.ndarray) -> np.ndarray:
    """Arm and leg joints relative to the neck, divided by H: (T, 20)."""
    origin, ok = neck(kp, valid)
    keep = (valid[:, LIMB_JOINTS] & ok[:, None]).T
    rel = np.empty((len(kp), len(LIMB_JOINTS), 2), np.float32)
    for c, v in enumerate(_coords(kp, LIMB_JOINTS)):
        rel[:, :, c] = ((v - origin[:, c]) / H * keep).T
    return rel.reshape(len(kp), -1)


def distance(kp: np.ndarray, valid: np.ndarray, H: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Left/right separations |d| / hip width, dx / H, dy / H per pair (T, 12), and validity."""
    a, b = np.array(PAIRS).T
    (xa, ya), (xb, yb) = _coords(kp, a), _coords(kp, b)
    dx, dy = xa - xb, ya - yb
    ok = (valid[:, a] & valid[:, b]).T
    lh, rh = J["l_hip"], J["r_hip"]
    hips_ok = valid[:, lh] & valid[:, rh]
    hx, hy = kp[:, lh, 0] - kp[:, rh, 0], kp[:, lh, 1] - kp[:, rh, 1]
    hip_w = np.maximum(np.where(hips_ok, np.sqrt(hx * hx + hy * hy), 0.0), HIP_FLOOR * H)
    out = np.concatenate([np.sqrt(dx * dx + dy * dy) / hip_w, dx / H, dy / H])
    ok = np.tile(ok, (3, 1))
    out *= ok
    return np.ascontiguousarray(out.T, np.float32), ok.T


def angles(kp: np.ndarray, valid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Raw angles (T, 16) in radians and their validity (T, 16).

    8 segment angles to the horizontal, 4 left-right differences (upper arm, forearm,
    thigh, shank), 4 cross-limb point-pair angles. Image y points down, so angles are
    taken with -dy to keep the usual counter-clockwise sense.
    """
    def seg(pairs):
        a, b = np.array(pairs).T
        (xa, ya), (xb, yb) = _coords(kp, a), _coords(kp, b)
        return np.arctan2(-(yb - ya), xb - xa), (valid[:, a] & valid[:, b]).T

    s, s_ok = seg(SEGMENTS)
    diff = wrap(s[:4] - s[4:])
    c, c_ok = seg(CROSS)
    ang = np.concatenate([s, diff, c])
    ok = np.concatenate([s_ok, s_ok[:4] & s_ok[4:], c_ok])
    return np.ascontiguousarray(np.where(ok, ang, 0.0).T), np.ascontiguousarray(ok.T)


def encode_angles(ang: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """sin/cos so nothing jumps at +-pi; a missing angle is (0, 0), not a real direction."""
    return np.concatenate([np.sin(ang) * ok, np.cos(ang) * ok], axis=1).astype(np.float32)


def wrap(a: np.ndarray) -> np.ndarray:
    """(a + pi) mod 2pi - pi, as ``%`` computes it, but with fmod (3x faster than ``%``)."""
    pi, two_pi = np.asarray(np.pi, a.dtype), np.asarray(2 * np.pi, a.dtype)
    r = np.fmod(a + pi, two_pi)
    r += np.where(r < 0, two_pi, 0)
    return r - pi


def time_diff(x: np.ndarray, ok: np.ndarray | None = None, angular: bool = False,
              first: np.ndarray | None = None) -> np.ndarray:
    """Causal first difference x_t - x_{t-1}; 0 at t=0 and where either end is missing.

    ``first`` (T,) bool marks rows that start a track when x holds several tracks end to end.
    """
    d = np.zeros_like(x)
    d[1:] = x[1:] - x[:-1]
    if angular:
        d = wrap(d)
    if ok is not None or first is not None:
        both = np.zeros(x.shape if ok is None else ok.shape, bool)
        both[1:] = True if ok is None else ok[1:] & ok[:-1]
        if first is not None:
            both[first] = False
        d *= both
    return d.astype(np.float32)
