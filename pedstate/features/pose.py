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


def pose_height(kp: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """H: height of the box spanned by the valid keypoints, (T,), floored at 1 px."""
    y = kp[..., 1]
    top = np.where(valid, y, np.inf).min(axis=1)
    bottom = np.where(valid, y, -np.inf).max(axis=1)
    h = np.where(valid.sum(axis=1) >= 2, bottom - top, 0.0)
    return np.maximum(h, MIN_HEIGHT).astype(np.float32)


def neck(kp: np.ndarray, valid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Midpoint of the shoulders (COCO-17 has no neck joint) and its validity."""
    ls, rs = J["l_shoulder"], J["r_shoulder"]
    ok = valid[:, ls] & valid[:, rs]
    return 0.5 * (kp[:, ls, :2] + kp[:, rs, :2]), ok


def position(kp: np.ndarray, valid: np.ndarray, H: np.ndarray) -> np.ndarray:
    """Arm and leg joints relative to the neck, divided by H: (T, 20)."""
    origin, ok = neck(kp, valid)
    rel = (kp[:, LIMB_JOINTS, :2] - origin[:, None]) / H[:, None, None]
    rel *= (valid[:, LIMB_JOINTS] & ok[:, None])[..., None]
    return rel.reshape(len(kp), -1).astype(np.float32)


def distance(kp: np.ndarray, valid: np.ndarray, H: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Left/right separations |d| / hip width, dx / H, dy / H per pair (T, 12), and validity."""
    a, b = np.array(PAIRS).T
    d = kp[:, a, :2] - kp[:, b, :2]
    ok = valid[:, a] & valid[:, b]
    hips_ok = valid[:, J["l_hip"]] & valid[:, J["r_hip"]]
    hip_w = np.where(hips_ok, np.linalg.norm(kp[:, J["l_hip"], :2] - kp[:, J["r_hip"], :2], axis=1), 0.0)
    hip_w = np.maximum(hip_w, HIP_FLOOR * H)
    norm = np.linalg.norm(d, axis=-1) / hip_w[:, None]
    xy = d / H[:, None, None]
    out = np.concatenate([norm, xy[..., 0], xy[..., 1]], axis=1)
    ok = np.tile(ok, 3)
    return (out * ok).astype(np.float32), ok


def angles(kp: np.ndarray, valid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Raw angles (T, 16) in radians and their validity (T, 16).

    8 segment angles to the horizontal, 4 left-right differences (upper arm, forearm,
    thigh, shank), 4 cross-limb point-pair angles. Image y points down, so angles are
    taken with -dy to keep the usual counter-clockwise sense.
    """
    def seg(pairs):
        a, b = np.array(pairs).T
        d = kp[:, b, :2] - kp[:, a, :2]
        return np.arctan2(-d[..., 1], d[..., 0]), valid[:, a] & valid[:, b]

    s, s_ok = seg(SEGMENTS)
    diff = wrap(s[:, :4] - s[:, 4:])
    c, c_ok = seg(CROSS)
    ang = np.concatenate([s, diff, c], axis=1)
    ok = np.concatenate([s_ok, s_ok[:, :4] & s_ok[:, 4:], c_ok], axis=1)
    return np.where(ok, ang, 0.0), ok


def encode_angles(ang: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """sin/cos so nothing jumps at +-pi; a missing angle is (0, 0), not a real direction."""
    return np.concatenate([np.sin(ang) * ok, np.cos(ang) * ok], axis=1).astype(np.float32)


def wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


def time_diff(x: np.ndarray, ok: np.ndarray | None = None, angular: bool = False) -> np.ndarray:
    """Causal first difference x_t - x_{t-1}; 0 at t=0 and where either end is missing."""
    d = np.zeros_like(x)
    d[1:] = x[1:] - x[:-1]
    if angular:
        d = wrap(d)
    if ok is not None:
        both = np.zeros_like(ok)
        both[1:] = ok[1:] & ok[:-1]
        d *= both
    return d.astype(np.float32)
