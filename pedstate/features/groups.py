"""Which feature groups a run uses, and extraction of all of them from one track.

Embedding groups (each gets its own Linear -> BatchNorm -> tanh in the model):
  position       arm/leg joints relative to the neck / H                     20
  distance       left/right separations (12), plus their time differences    12 (+12)
  angle          static angles, sin/cos                                       32
  angle_dynamic  wrapped time differences of the 16 raw angles                16
  box            the bounding-box track alone                                  5
``dynamic=False`` drops the time differences inside ``distance`` and the
``angle_dynamic`` group (the paper's "without dynamic" ablation).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pedstate.features import pose
from pedstate.features.box import box_features
from pedstate.tracks.track import Track

GROUPS = ("position", "distance", "angle", "angle_dynamic", "box")
POSE_GROUPS = GROUPS[:4]


@dataclass
class FeatureConfig:
    """Example:
        >>> cfg = FeatureConfig(groups=["position", "distance"], dynamic=False)
        >>> group_dims(cfg)
        {'position': 20, 'distance': 12}
    """

    groups: list[str] = field(default_factory=lambda: list(POSE_GROUPS))
    dynamic: bool = True
    conf_threshold: float = 0.2

    def __post_init__(self):
        self.groups = list(self.groups)
        unknown = [g for g in self.groups if g not in GROUPS]
        if unknown or not self.groups:
            raise ValueError(f"features.groups: unknown or empty groups {unknown or self.groups}; "
                             f"choose from {list(GROUPS)}")
        if len(set(self.groups)) != len(self.groups):
            raise ValueError(f"features.groups lists a group twice: {self.groups}")
        if not self.dynamic and self.groups == ["angle_dynamic"]:
            raise ValueError("features: angle_dynamic is the only group but dynamic=false removes it")
        if not self.dynamic:
            self.groups = [g for g in self.groups if g != "angle_dynamic"]


def group_dims(cfg: FeatureConfig) -> dict[str, int]:
    dims = {"position": 20, "distance": 24 if cfg.dynamic else 12, "angle": 32,
            "angle_dynamic": 16, "box": 5}
    return {g: dims[g] for g in cfg.groups}


def extract(track: Track, cfg: FeatureConfig) -> dict[str, np.ndarray]:
    """All configured groups for one track: name -> (T, d) float32, finite."""
    out = {}
    if any(g in POSE_GROUPS for g in cfg.groups):
        kp = track.keypoints
        valid = pose.valid_joints(kp, cfg.conf_threshold) & track.pose_mask[:, None]
        H = pose.pose_height(kp, valid)
        if "position" in cfg.groups:
            out["position"] = pose.position(kp, valid, H)
        if "distance" in cfg.groups:
            d, ok = pose.distance(kp, valid, H)
            if cfg.dynamic:
                d = np.concatenate([d, pose.time_diff(d, ok)], axis=1)
            out["distance"] = d
        if "angle" in cfg.groups or "angle_dynamic" in cfg.groups:
            ang, ok = pose.angles(kp, valid)
            if "angle" in cfg.groups:
                out["angle"] = pose.encode_angles(ang, ok)
            if "angle_dynamic" in cfg.groups:
                out["angle_dynamic"] = pose.time_diff(ang, ok, angular=True)
    if "box" in cfg.groups:
        out["box"] = box_features(track.boxes)
    return {g: out[g] for g in cfg.groups}
