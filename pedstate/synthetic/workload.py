"""Benchmark workloads: JAAD-sized sets of gait-like tracks, generated in memory in a second.

Only sizes and shapes matter for speed, so these are deliberately simple: a rest skeleton
whose legs and arms swing when walking, per-joint noise, missing joints, JAAD-like track
lengths (mean ~190 frames) and label mix (~84% walking, some walk/stand transitions).
The embedded default dataset (``pedstate.synthetic``) is the realistic generator; this one
keeps the benchmarks independent of it and of files on disk.

Example:
    >>> src = GaitTracks(train_frames=2000, val_frames=500, test_frames=0)
    >>> data = src.load()
    >>> sum(len(t) for t in data["train"]) >= 2000, data["test"]
    (True, [])
"""

from __future__ import annotations

import numpy as np

from pedstate.tracks.keypoints import NUM_JOINTS, J
from pedstate.tracks.track import STANDING, WALKING, Track

# Rest pose in body heights (y down, nose at 0, ankles at 1): x, y per COCO-17 joint.
REST = np.array([
    (0.0, 0.0), (0.02, -0.02), (-0.02, -0.02), (0.04, 0.0), (-0.04, 0.0), (0.11, 0.15), (-0.11, 0.15),
    (0.13, 0.33), (-0.13, 0.33), (0.14, 0.48), (-0.14, 0.48), (0.06, 0.51), (-0.06, 0.51),
    (0.07, 0.75), (-0.07, 0.75), (0.07, 1.0), (-0.07, 1.0),
], np.float32)  # fmt: skip
SWING = {J["l_ankle"]: 0.15, J["r_ankle"]: -0.15, J["l_knee"]: 0.07, J["r_knee"]: -0.07,
         J["l_wrist"]: -0.06, J["r_wrist"]: 0.06}  # fmt: skip
JAAD_TRAIN_FRAMES = 67_957  # the paper's train+val frames (high_visibility split, occlusion <= part)


def gait_track(rng: np.random.Generator, T: int, index: int, walking_fraction: float = 0.84) -> Track:
    """One pedestrian: mostly walking or standing, a third of them switching once."""
    labels = np.full(T, WALKING if rng.random() < walking_fraction else STANDING, np.int8)
    if rng.random() < 0.3:
        labels[rng.integers(1, T) if T > 1 else 0:] ^= 1  # one walk/stand transition
    amp = np.where(labels == WALKING, 1.0, 0.03)[:, None]
    phase = np.sin(2 * np.pi * np.arange(T) / rng.uniform(25, 35) + rng.uniform(0, 2 * np.pi))[:, None]
    xy = np.repeat(REST[None], T, axis=0)
    for j, a in SWING.items():
        xy[:, j, 0] += (a * amp * phase)[:, 0]
    height, centre = rng.uniform(40, 300), rng.uniform([200, 300], [1700, 700])
    drift = np.cumsum(amp[:, 0] * rng.uniform(-3, 3)) if T else np.zeros(0)
    xy = xy * height + centre + rng.normal(0, 0.01 * height, xy.shape)
    xy[:, :, 0] += drift[:, None]
    conf = np.clip(rng.normal(0.7, 0.25, (T, NUM_JOINTS)), 0, 1)  # some joints below threshold
    kp = np.concatenate([xy, conf[..., None]], axis=-1)
    boxes = np.concatenate([xy.min(1) - 5, xy.max(1) + 5], axis=1)
    pose_mask = rng.random(T) > 0.05
    return Track("video_bench", f"0_{index}b", np.arange(T), kp, boxes, labels, pose_mask)


def gait_tracks(num_frames: int, seed: int = 0, mean_len: float = 193.0) -> list[Track]:
    """Tracks of JAAD-like lengths (log-normal, 10..1500 frames) totalling >= num_frames."""
    rng = np.random.default_rng(seed)
    out, n = [], 0
    while n < num_frames:
        T = int(np.clip(rng.lognormal(np.log(mean_len) - 0.5, 1.0), 10, 1500))
        out.append(gait_track(rng, T, len(out)))
        n += T
    return out


class GaitTracks:
    """A data source (``load() -> {subset: [Track]}``) of generated tracks, for benchmarks.

    The default sizes are JAAD's: ~68k training frames; validation a fifth of that.
    """

    def __init__(self, train_frames: int = JAAD_TRAIN_FRAMES, val_frames: int = 13_600,
                 test_frames: int = 0, seed: int = 0):
        self.sizes = {"train": train_frames, "val": val_frames, "test": test_frames}
        self.seed = seed

    def load(self) -> dict[str, list[Track]]:
        return {k: gait_tracks(n, self.seed + i) if n else [] for i, (k, n) in enumerate(self.sizes.items())}
