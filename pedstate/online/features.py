"""Feature groups one frame at a time for N tracks, equal to ``features.extract`` on whole tracks.

Static features are frame-local, so the functions of ``features.pose`` run on the N current
rows as if they were N frames. Dynamic features need the previous observation of each track:
its 12 distance features and 16 raw angles with their validity, kept per slot here. The
difference is taken by ``pose.time_diff`` itself on the (previous, current) pair, so the
online and batch definitions cannot drift apart. Box features come from ``BoxStream``.
"""

from __future__ import annotations

import numpy as np

from pedstate.features import FeatureConfig
from pedstate.features import pose
from pedstate.features.box import BoxStream
from pedstate.features.groups import POSE_GROUPS, group_dims


class FeatureStream:
    """Per-slot feature history; ``step`` returns {group: (N, d) float32} in config order.

    Example:
        >>> kp = np.random.default_rng(0).uniform(0, 100, (5, 17, 3)).astype(np.float32)
        >>> kp[..., 2] = 0.9
        >>> ang, ok = pose.angles(kp, pose.valid_joints(kp, 0.2))
        >>> fs = FeatureStream(FeatureConfig(), capacity=1)
        >>> rows = [fs.step(kp[t:t + 1], None, np.array([t == 0]), np.array([0])) for t in range(5)]
        >>> online = np.concatenate([r["angle_dynamic"] for r in rows])
        >>> bool(np.allclose(online, pose.time_diff(ang, ok, angular=True), atol=1e-6))
        True
    """

    def __init__(self, cfg: FeatureConfig, capacity: int):
        self.cfg = cfg
        self.dims = group_dims(cfg)
        self.pose = any(g in POSE_GROUPS for g in cfg.groups)
        self.dyn_dist = cfg.dynamic and "distance" in cfg.groups
        self.dyn_ang = "angle_dynamic" in cfg.groups
        self.need_angles = self.dyn_ang or "angle" in cfg.groups
        self.box = BoxStream(capacity) if "box" in cfg.groups else None
        self.capacity = 0
        self.prev_dist = np.zeros((0, 12), np.float32)
        self.prev_dist_ok = np.zeros((0, 12), bool)
        self.prev_ang = np.zeros((0, 16), np.float32)
        self.prev_ang_ok = np.zeros((0, 16), bool)
        self.resize(capacity)

    def resize(self, n: int) -> None:
        """Grow to n slots; a slot's history is ignored until its track's first step (``new``)."""
        if n <= self.capacity:
            return
        grow = lambda a: np.concatenate([a, np.zeros((n - len(a), *a.shape[1:]), a.dtype)])  # noqa: E731
        self.prev_dist, self.prev_dist_ok = grow(self.prev_dist), grow(self.prev_dist_ok)
        self.prev_ang, self.prev_ang_ok = grow(self.prev_ang), grow(self.prev_ang_ok)
        if self.box is not None:
            self.box.resize(n)
        self.capacity = n

    def step(self, keypoints: np.ndarray | None, boxes: np.ndarray | None, new: np.ndarray,
             slots: np.ndarray) -> dict[str, np.ndarray]:
        """keypoints (N, 17, 3) (conf 0 = missing joint), boxes (N, 4) xyxy, new (N,) bool, slots (N,)."""
        out = {}
        if self.pose:
            kp = keypoints
            valid = pose.valid_joints(kp, self.cfg.conf_threshold)
            H = pose.pose_height(kp, valid)
            if "position" in self.dims:
                out["position"] = pose.position(kp, valid, H)
            if "distance" in self.dims:
                d, ok = pose.distance(kp, valid, H)
                if self.dyn_dist:
                    d = np.concatenate([d, self._diff(d, ok, new, slots, self.prev_dist, self.prev_dist_ok)], axis=1)
                out["distance"] = d
            if self.need_angles:
                ang, ok = pose.angles(kp, valid)
                if "angle" in self.dims:
                    out["angle"] = pose.encode_angles(ang, ok)
                if self.dyn_ang:
                    out["angle_dynamic"] = self._diff(ang, ok, new, slots, self.prev_ang, self.prev_ang_ok,
                                                      angular=True)
        if self.box is not None:
            out["box"] = self.box.step(boxes, new, slots)
        return {g: out[g] for g in self.dims}

    @staticmethod
    def _diff(x, ok, new, slots, prev, prev_ok, angular=False) -> np.ndarray:
        """``pose.time_diff`` on the (previous, current) pair; a new track has no previous frame."""
        prev_ok_rows = prev_ok[slots] & ~new[:, None]
        d = pose.time_diff(np.stack([prev[slots], x]), np.stack([prev_ok_rows, ok]), angular=angular)[1]
        prev[slots], prev_ok[slots] = x, ok
        return d
