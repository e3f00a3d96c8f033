"""Which feature groups a run uses, and extraction of all of them from one track.

Embedding groups (each gets its own Linear -> BatchNorm -> tanh in the model):
  position       arm/leg joints relative to the neck / H                     20
  distance       left/right separations (12), plus their time differences    12 (+12)
  angle          static angles, sin/cos                                       32
  angle_dynamic  wrapped time differences of the 16 raw angles                16
  box            the bounding-box track alone, with the ego-vehicle state     66
  scale          rate of change of the neck-to-ankle log length, 2/8/30 frames  3
  relative       position minus its causal running mean (``ALPHA``)          20
  relative_distance  the 12 static distances minus their running mean        12
  drift          the body centre's image velocity less the car's forward flow,  6
                 per body length, x and y over 2/8/30 frames
  age            a track's first frame (1, else 0), and min(frames since, AGE) / AGE  2
The relative groups cancel what is static in a track (build, stance: an offset of the position
and distance values) and keep the motion about it. A frame without a pose (or joints) has those
values 0, and the mean takes them in like any other frame. Drift is motion across the image that
needs no legs (a walker whose two legs a pose estimator draws on one still moves); the car's
forward motion is removed, its turning is not, so it is evidence to weigh, not a verdict. Age
says a track has no history yet: its first frames' time differences are 0, not a still body.
``dynamic=False`` drops the time differences inside ``distance`` and the
``angle_dynamic`` group (the paper's "without dynamic" ablation).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pedstate.errors import InputError
from pedstate.features import pose
from pedstate.features.box import DIM as BOX_DIM
from pedstate.features.box import box_features
from pedstate.features.drift import DIM as DRIFT_DIM
from pedstate.features.drift import drift_features
from pedstate.features.scale import DIM as SCALE_DIM
from pedstate.features.scale import scale_features
from pedstate.tracks.track import Track

GROUPS = ("position", "distance", "angle", "angle_dynamic", "box", "scale", "relative", "relative_distance", "drift",
          "age")
PAPER_GROUPS = GROUPS[:4]  # the paper's four: the default
POSE_GROUPS = (*PAPER_GROUPS, "scale", "relative", "relative_distance", "drift")  # the groups that read keypoints
ALPHA = 1.0 / 30  # the running pose's weight per frame: about a second's memory at 30 fps


AGE = 30  # frames: how long a track is young


def track_age(T: int, seen: np.ndarray | None = None) -> np.ndarray:
    """(T, 2): [a first frame (1, else 0), min(frames since the track's first, AGE) / AGE]: zero
    time differences at a track's start mean no history, not a still body."""
    t = np.arange(T) if seen is None else seen
    return np.column_stack([t == 0, np.minimum(t, AGE) / AGE]).astype(np.float32)


def running_deviation(x: np.ndarray) -> np.ndarray:
    """(T, d) -> x minus its causal exponential running mean (the first frame: itself)."""
    from scipy.signal import lfilter

    if not len(x):
        return x
    m = lfilter([ALPHA], [1.0, -(1.0 - ALPHA)], x, axis=0, zi=((1.0 - ALPHA) * x[:1]))[0]
    return (x - m).astype(np.float32)


@dataclass
class FeatureConfig:
    """Example:
        >>> cfg = FeatureConfig(groups=["position", "distance"], dynamic=False)
        >>> group_dims(cfg)
        {'position': 20, 'distance': 12}
    """

    groups: list[str] = field(default_factory=lambda: list(PAPER_GROUPS))
    dynamic: bool = True
    conf_threshold: float = 0.2

    def __post_init__(self):
        self.groups = list(self.groups)
        unknown = [g for g in self.groups if g not in GROUPS]
        if unknown or not self.groups:
            raise InputError("config", "features", f"features.groups: unknown or empty groups {unknown or self.groups}",
                             f"choose from {list(GROUPS)}")
        if len(set(self.groups)) != len(self.groups):
            raise InputError("config", "features", f"features.groups lists a group twice: {self.groups}",
                             "name each group once")
        if not isinstance(self.dynamic, bool):
            raise InputError("config", "features", f"features.dynamic must be true or false, got {self.dynamic!r}",
                             "features.dynamic=true")
        if isinstance(self.conf_threshold, bool) or not isinstance(self.conf_threshold, (int, float)) \
                or not 0 <= self.conf_threshold <= 1:
            raise InputError("config", "features",
                             f"features.conf_threshold must be a number in [0, 1], got {self.conf_threshold!r}",
                             "e.g. features.conf_threshold=0.2")
        if not self.dynamic and self.groups == ["angle_dynamic"]:
            raise InputError("config", "features", "angle_dynamic is the only group but dynamic=false removes it",
                             "add a group or set features.dynamic=true")
        if not self.dynamic:
            self.groups = [g for g in self.groups if g != "angle_dynamic"]


def group_dims(cfg: FeatureConfig) -> dict[str, int]:
    dims = {"position": 20, "distance": 24 if cfg.dynamic else 12, "angle": 32,
            "angle_dynamic": 16, "box": BOX_DIM, "scale": SCALE_DIM, "relative": 20, "relative_distance": 12,
            "drift": DRIFT_DIM, "age": 2}
    return {g: dims[g] for g in cfg.groups}


def extract(track: Track, cfg: FeatureConfig) -> dict[str, np.ndarray]:
    """All configured groups for one track: name -> (T, d) float32, finite."""
    return extract_many([track], cfg)[0]


def extract_many(tracks: list[Track], cfg: FeatureConfig, block: int = 4096) -> list[dict[str, np.ndarray]]:
    """``extract`` of each track, the same numbers, computed over ~``block`` frames at a time.

    Short tracks are laid end to end (time differences restart at each track's first frame),
    so a dataset of JAAD-length tracks costs a few NumPy calls per block instead of per
    track, on arrays small enough to stay in cache.
    """
    out: list[dict[str, np.ndarray]] = []
    for chunk in _blocks(tracks, block):
        ends = np.cumsum([len(t) for t in chunk])
        starts = ends - [len(t) for t in chunk]
        pose_feats = {}
        if any(g in POSE_GROUPS for g in cfg.groups):
            kp = np.concatenate([t.keypoints for t in chunk])
            mask = np.concatenate([t.pose_mask for t in chunk])
            first = np.zeros(len(kp), bool)
            first[starts[starts < len(kp)]] = True  # an empty last track starts nothing
            pose_feats = _pose_groups(kp, mask, first, cfg)
        for s, e, t in zip(starts, ends, chunk):
            feats = {g: x[s:e] for g, x in pose_feats.items()}
            if "box" in cfg.groups:
                feats["box"] = box_features(t.boxes, t.ego, t.image_width)
            if "scale" in cfg.groups or "drift" in cfg.groups:
                valid = (t.keypoints[..., 2] >= cfg.conf_threshold) & t.pose_mask[:, None]
            if "scale" in cfg.groups:
                feats["scale"] = scale_features(t.keypoints, valid)
            if "drift" in cfg.groups:
                feats["drift"] = drift_features(t.keypoints, valid, t.image_width)
            if "age" in cfg.groups:
                feats["age"] = track_age(len(t))
            if "relative" in cfg.groups:
                feats["relative"] = running_deviation(feats["_position"])
            if "relative_distance" in cfg.groups:
                feats["relative_distance"] = running_deviation(feats["_distance"])
            out.append({g: feats[g] for g in cfg.groups})
    return out


def _blocks(tracks: list[Track], block: int):
    chunk, n = [], 0
    for t in tracks:
        if chunk and n + len(t) > block:
            yield chunk
            chunk, n = [], 0
        chunk.append(t)
        n += len(t)
    if chunk:
        yield chunk


def _pose_groups(kp: np.ndarray, pose_mask: np.ndarray, first: np.ndarray, cfg: FeatureConfig) -> dict:
    """The pose groups of frames laid end to end; ``first`` marks each track's first frame."""
    out = {}
    x, y, conf = pose.planar(kp)
    v = (conf >= cfg.conf_threshold) & pose_mask  # = valid_joints & pose_mask, joint-major
    H = pose.pose_height_rows(y, v)
    if "position" in cfg.groups or "relative" in cfg.groups:
        out["_position"] = pose.position_rows(x, y, v, H)  # the relative group's input, once
        if "position" in cfg.groups:
            out["position"] = out["_position"]
    if "distance" in cfg.groups or "relative_distance" in cfg.groups:
        d, ok = pose.distance_rows(x, y, v, H)
        out["_distance"] = d
        if "distance" in cfg.groups:
            out["distance"] = np.concatenate([d, pose.time_diff(d, ok, axis=1, first=first)]) if cfg.dynamic else d
    if "angle" in cfg.groups or "angle_dynamic" in cfg.groups:
        ang, ok = pose.angles_rows(x, y, v)
        if "angle" in cfg.groups:
            out["angle"] = pose.encode_angles(ang, ok, axis=0)
        if "angle_dynamic" in cfg.groups:
            out["angle_dynamic"] = pose.time_diff(ang, ok, angular=True, axis=1, first=first)
    return {g: pose.rows_to_frames(x) for g, x in out.items()}
