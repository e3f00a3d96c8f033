"""Small generated tracks, and where the project and ../shared are."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pedstate.tracks.keypoints import NUM_JOINTS, J
from pedstate.tracks.track import Track

ROOT = Path(__file__).resolve().parents[2]
SHARED = ROOT.parent / "shared"

# A standing figure in a normalised frame (y down, height ~1.7 from ankle to nose).
REST = {
    "nose": (0.0, 0.0), "l_eye": (0.03, -0.03), "r_eye": (-0.03, -0.03), "l_ear": (0.07, 0.0),
    "r_ear": (-0.07, 0.0), "l_shoulder": (0.18, 0.25), "r_shoulder": (-0.18, 0.25),
    "l_elbow": (0.22, 0.55), "r_elbow": (-0.22, 0.55), "l_wrist": (0.24, 0.8), "r_wrist": (-0.24, 0.8),
    "l_hip": (0.1, 0.85), "r_hip": (-0.1, 0.85), "l_knee": (0.11, 1.25), "r_knee": (-0.11, 1.25),
    "l_ankle": (0.12, 1.65), "r_ankle": (-0.12, 1.65),
}  # fmt: skip


def make_track(T: int = 50, walking: bool = True, seed: int = 0, scale: float = 100.0,
               offset=(500.0, 300.0)) -> Track:
    """A figure whose legs and arms swing in counter-phase when walking; noise per joint."""
    rng = np.random.default_rng(seed)
    base = np.array([REST[n] for n in sorted(REST, key=J.get)], np.float32)
    t = np.arange(T)[:, None]
    phase = np.sin(2 * np.pi * t / 30.0) * (0.25 if walking else 0.01)
    xy = np.repeat(base[None], T, axis=0)
    for side, sign in (("l", 1), ("r", -1)):
        xy[:, J[f"{side}_ankle"], 0] += (sign * phase)[:, 0]
        xy[:, J[f"{side}_knee"], 0] += (0.5 * sign * phase)[:, 0]
        xy[:, J[f"{side}_wrist"], 0] -= (0.5 * sign * phase)[:, 0]
    xy += rng.normal(0, 0.005, xy.shape)
    xy = xy * scale + np.asarray(offset, np.float32)
    kp = np.concatenate([xy, np.full((T, NUM_JOINTS, 1), 0.9, np.float32)], axis=-1)
    lo, hi = xy.min(1), xy.max(1)
    boxes = np.concatenate([lo - 5, hi + 5], axis=1)
    labels = np.full(T, 1 if walking else 0)
    return Track("video_test", f"0_1_{seed}b", np.arange(T), kp, boxes, labels, np.ones(T, bool))
