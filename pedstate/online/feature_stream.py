"""Feature groups one frame at a time for N tracks, equal to ``features.extract`` on whole tracks.

Static features are frame-local, so the joint-major functions of ``features.pose`` (the ones
``extract`` uses) run on the N current rows as if they were N frames. Dynamic features need the
previous observation of each track: its 12 distance features and 16 raw angles with their
validity, kept per slot here; the difference is what ``pose.time_diff`` computes at one step
(x_t - x_{t-1}, angles wrapped by ``pose.wrap``, 0 unless both ends are valid), written out for
one step because time_diff's general machinery costs more than the arithmetic here. The relative
groups keep each slot's running mean of their values (``ema``). The parity tests hold the two to
each other. Box features come from ``BoxStream``.

``jit=True`` (the fast backend, numba) computes the pose groups in one compiled pass over the N
rows (``pose_kernel.step``) instead of ~100 NumPy calls, into a reused buffer; the scale and drift
groups' few differences per row come from their streams into its rows after it, and the age
group's two values from a per-slot frame count.
"""

from __future__ import annotations

import numpy as np

from pedstate.features import FeatureConfig, pose
from pedstate.features.box import BoxStream
from pedstate.features.drift import DriftStream
from pedstate.features.groups import ALPHA, POSE_GROUPS, group_dims, track_age
from pedstate.features.scale import ScaleStream
from pedstate.online import kernels, pose_kernel


class FeatureStream:
    """Per-slot feature history; ``step`` returns the groups side by side, (N, D) float32.

    Example:
        >>> kp = np.random.default_rng(0).uniform(0, 100, (5, 17, 3)).astype(np.float32)
        >>> kp[..., 2] = 0.9
        >>> ang, ok = pose.angles(kp, pose.valid_joints(kp, 0.2))
        >>> fs = FeatureStream(FeatureConfig(groups=["angle_dynamic"]), capacity=1)
        >>> rows = [fs.step(kp[t:t + 1], None, np.array([t == 0]), np.array([0])) for t in range(5)]
        >>> bool(np.allclose(np.concatenate(rows), pose.time_diff(ang, ok, angular=True), atol=1e-6))
        True
    """

    def __init__(self, cfg: FeatureConfig, capacity: int, groups: list[str] | None = None, jit: bool = False,
                 image_width: float = 1920.0):
        if jit and not kernels.AVAILABLE:
            raise ImportError("FeatureStream(jit=True) needs numba: pip install numba")
        self.cfg, self.jit = cfg, jit
        self.groups = list(groups or cfg.groups)
        dims = group_dims(cfg)
        self.dims = {g: dims[g] for g in self.groups}
        self.pose = any(g in POSE_GROUPS for g in self.groups)
        self.dyn_dist = cfg.dynamic and "distance" in self.groups
        # The box group reads image position (distance to the frame's sides): the camera's width.
        self.box = BoxStream(capacity, image_width=image_width) if "box" in self.groups else None
        self.scale = ScaleStream(capacity) if "scale" in self.groups else None
        self.drift = DriftStream(capacity, image_width) if "drift" in self.groups else None
        self.ema = np.zeros((0, pose_kernel.NEMA), np.float64)  # the relative groups' running means, per slot
        self.capacity = 0
        self.seen = np.zeros(0, np.int64)  # the age group's frames since each slot's track began
        self.prev = {k: np.zeros((0, d), np.float32) for k, d in (("dist", 12), ("ang", 16))}
        self.prev_ok = {k: np.zeros((0, d), bool) for k, d in (("dist", 12), ("ang", 16))}
        if jit:
            self.prev_jit = np.zeros((0, pose_kernel.NPREV))  # the kernel's layout of the history, NaN = none
            ends = np.cumsum(list(self.dims.values()))
            starts = {g: int(e - d) for (g, d), e in zip(self.dims.items(), ends)}
            self.cols = np.array([starts.get("position", -1), starts.get("distance", -1), self.dyn_dist,
                                  starts.get("angle", -1), starts.get("angle_dynamic", -1), starts.get("box", -1),
                                  ends[-1], starts.get("relative", -1), starts.get("relative_distance", -1)], np.int64)
            self.out_t = np.zeros((int(ends[-1]), 0), np.float32)  # the kernel's output, transposed
            self.scale_rows, self.drift_rows, self.age_rows = (
                slice(starts.get(g, 0), starts.get(g, 0) + self.dims.get(g, 0)) for g in ("scale", "drift", "age"))
        self.resize(capacity)
        if jit:  # numba compiles on the first call: now, not on the first frame
            self._kernel(np.zeros((0, 17, 3), np.float32), np.zeros((0, 0), np.float32), np.zeros(0, np.int64),
                         np.zeros(0, bool))

    def resize(self, n: int) -> None:
        """Grow to n slots; a slot's history is ignored until its track's first step (``new``)."""
        if n <= self.capacity:
            return
        grow = lambda a: np.concatenate([a, np.zeros((n - len(a), a.shape[1]), a.dtype)])  # noqa: E731
        self.prev = {k: grow(a) for k, a in self.prev.items()}
        self.prev_ok = {k: grow(a) for k, a in self.prev_ok.items()}
        self.ema = grow(self.ema)
        self.seen = np.concatenate([self.seen, np.zeros(n - len(self.seen), np.int64)])
        if self.jit:
            self.prev_jit = np.concatenate([self.prev_jit, np.full((n - len(self.prev_jit), pose_kernel.NPREV), np.nan)])
            self.out_t = np.zeros((len(self.out_t), n), np.float32)
        if self.box is not None:
            self.box.resize(n)
        if self.scale is not None:
            self.scale.resize(n)
        if self.drift is not None:
            self.drift.resize(n)
        self.capacity = n

    def step(self, keypoints: np.ndarray | None, boxes: np.ndarray | None, new: np.ndarray, slots: np.ndarray,
             ego: np.ndarray | None = None) -> np.ndarray:
        """keypoints (N, 17, 3) (conf 0 = missing joint), boxes (N, 4) xyxy, new (N,) bool, slots (N,),
        ego (N,) ego-vehicle codes or None -> (N, D), the groups in ``self.groups`` order (with ``jit``,
        a view of a buffer that the next step overwrites)."""
        if self.jit:
            return self._step_jit(keypoints, boxes, new, slots, ego)
        rows = {}  # joint-major (d, N) like extract's, transposed once at the end
        if self.pose:
            x, y, conf = pose.planar(keypoints)
            v = conf >= self.cfg.conf_threshold
            H = pose.pose_height_rows(y, v)
            if "position" in self.dims or "relative" in self.dims:
                p = pose.position_rows(x, y, v, H)
                if "position" in self.dims:
                    rows["position"] = p
                if "relative" in self.dims:
                    rows["relative"] = self._deviation(p, slice(0, 20), new, slots)
            if "distance" in self.dims or "relative_distance" in self.dims:
                d, ok = pose.distance_rows(x, y, v, H)
                if "relative_distance" in self.dims:
                    rows["relative_distance"] = self._deviation(d, slice(20, 32), new, slots)
                if "distance" in self.dims:
                    rows["distance"] = (np.concatenate([d, self._diff("dist", d, ok, new, slots)]) if self.dyn_dist
                                        else d)
            if "angle" in self.dims or "angle_dynamic" in self.dims:
                ang, ok = pose.angles_rows(x, y, v)
                if "angle" in self.dims:
                    rows["angle"] = pose.encode_angles(ang, ok, axis=0)
                if "angle_dynamic" in self.dims:
                    rows["angle_dynamic"] = self._diff("ang", ang, ok, new, slots, angular=True)
        if self.box is not None:
            rows["box"] = self.box.step(boxes, new, slots, ego).T
        if self.scale is not None:
            rows["scale"] = self.scale.step(keypoints, v.T, new, slots).T
        if self.drift is not None:
            rows["drift"] = self.drift.step(keypoints, v.T, new, slots).T
        if "age" in self.dims:
            rows["age"] = self._age(new, slots).T
        out = np.concatenate([rows[g] for g in self.groups]).T
        return np.ascontiguousarray(out, np.float32)

    def _step_jit(self, keypoints, boxes, new, slots, ego) -> np.ndarray:
        kp = np.zeros((0, 17, 3), np.float32) if keypoints is None else np.ascontiguousarray(keypoints, np.float32)
        box = self.box.step(boxes, new, slots, ego) if self.box is not None else np.zeros((0, 0), np.float32)
        self._kernel(kp, box, np.asarray(slots, np.int64), np.asarray(new, bool))
        if self.scale is not None or self.drift is not None:  # not in the compiled pass: a few differences per row
            valid = kp[..., 2] >= self.cfg.conf_threshold
        if self.scale is not None:
            self.out_t[self.scale_rows, :len(new)] = self.scale.step(kp, valid, new, slots).T
        if self.drift is not None:
            self.out_t[self.drift_rows, :len(new)] = self.drift.step(kp, valid, new, slots).T
        if "age" in self.dims:
            self.out_t[self.age_rows, :len(new)] = self._age(new, slots).T
        return self.out_t[:, :len(new)].T  # (N, D), Fortran order: BLAS reads it without a copy

    def _kernel(self, kp, box, slots, new) -> None:
        # N <= capacity and slots < capacity (the estimator's slots): the kernel does not check bounds.
        pose_kernel.step(kp, box, slots, new, np.float32(self.cfg.conf_threshold), self.prev_jit, self.ema,
                         self.cols, self.out_t)

    def _age(self, new, slots) -> np.ndarray:
        """(N, 2) ``groups.track_age`` at each slot's count; a new track (a reused slot too) starts at 0."""
        seen = np.where(new, 0, self.seen[slots] + 1)
        self.seen[slots] = seen
        return track_age(len(new), seen)

    def _deviation(self, x, cols, new, slots) -> np.ndarray:
        """(d, N) values minus their causal running mean (``groups.running_deviation`` one step at a
        time), kept in ``cols`` of each slot's ``ema`` row; a new track's mean starts at its value."""
        x = x.T.astype(np.float64)
        m = self.ema[slots, cols]
        m = np.where(new[:, None], x, m + ALPHA * (x - m))
        self.ema[slots, cols] = m
        return (x - m).T.astype(np.float32)

    def _diff(self, key, x, ok, new, slots, angular=False) -> np.ndarray:
        """``pose.time_diff``'s last step on (previous, current), (d, N); a new track has no previous frame."""
        prev, prev_ok = self.prev[key], self.prev_ok[key]
        d = x - prev[slots].T
        if angular:
            d = pose.wrap(d)
        both = prev_ok[slots].T & ok
        both &= ~new
        d *= both
        prev[slots], prev_ok[slots] = x.T, ok.T
        return d.astype(np.float32, copy=False)
