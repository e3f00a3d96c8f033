"""Training copies of tracks with another apparent build: no class information in body shape.

How far apart the hip and shoulder keypoints look, and how long the limbs and the torso are,
depends on the person and on where a pose estimator puts those points (joint centres in motion
capture, the body's outline in COCO annotations), not on whether the person walks. A model can
still learn them as a cue when they go with the view or the class in its training data, and
then fails on the next camera or estimator. Each copy here redraws them for a whole track:
hip and shoulder keypoints moved towards or away from their midpoints (the legs and arms stay:
an estimator's convention), upper and lower limbs and the torso lengthened or shortened (the
joints below follow: a body's build). Motion is untouched: every change is one factor per track.

Example:
    >>> import numpy as np
    >>> from pedstate.tracks.track import Track
    >>> kp = np.zeros((2, 17, 3), np.float32); kp[..., 2] = 1.0
    >>> kp[:, 11, 0], kp[:, 12, 0] = 110.0, 90.0   # hips 20 px apart
    >>> t = Track("v", "1", [0, 1], kp, [[0, 0, 200, 400]] * 2, [1, 1], [True, True])
    >>> out = BodyShape(hip_width=(0.5, 0.5), shoulder_width=(1, 1), limb_length=0, torso_length=0)(
    ...     t, np.random.default_rng(0))
    >>> float(out.keypoints[0, 11, 0] - out.keypoints[0, 12, 0])
    10.0
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pedstate.tracks.keypoints import J
from pedstate.tracks.track import Track

# (parent, child, grandchild) chains per side: the child moves along parent->child, the
# grandchild with it and along child->grandchild.
ARMS = [(J["l_shoulder"], J["l_elbow"], J["l_wrist"]), (J["r_shoulder"], J["r_elbow"], J["r_wrist"])]
LEGS = [(J["l_hip"], J["l_knee"], J["l_ankle"]), (J["r_hip"], J["r_knee"], J["r_ankle"])]
UPPER = list(range(J["l_hip"]))  # face, shoulders, arms: what sits on the torso


@dataclass
class BodyShape:
    """One random build per call: factors drawn log-uniform in the width ranges, and
    ``exp(N(0, sd))`` for the lengths (left and right alike, as bodies are). ``copies``: how
    many reshaped copies of each training track the data module keeps beside it."""

    copies: int = 2
    hip_width: tuple[float, float] = (0.6, 1.6)
    shoulder_width: tuple[float, float] = (0.65, 1.5)
    limb_length: float = 0.08
    torso_length: float = 0.08

    def __post_init__(self):
        if isinstance(self.copies, bool) or not isinstance(self.copies, int) or self.copies < 1:
            raise ValueError(f"loader.body_shape.copies must be a positive integer, got {self.copies!r}")
        self.hip_width, self.shoulder_width = tuple(self.hip_width), tuple(self.shoulder_width)
        for name in ("hip_width", "shoulder_width"):
            lo, hi = getattr(self, name)
            if not 0 < lo <= hi:
                raise ValueError(f"loader.body_shape.{name} must be [low, high] with 0 < low <= high, got {[lo, hi]}")
        for name in ("limb_length", "torso_length"):
            if not 0 <= getattr(self, name) < 1:
                raise ValueError(f"loader.body_shape.{name} must be a standard deviation in [0, 1)")

    def __call__(self, track: Track, rng: np.random.Generator) -> Track:
        kp = track.keypoints.copy()
        xy, ok = kp[..., :2], kp[..., 2] > 0
        width = lambda r: float(np.exp(rng.uniform(np.log(r[0]), np.log(r[1]))))  # noqa: E731
        length = lambda sd: float(np.exp(rng.normal(0.0, sd))) if sd else 1.0  # noqa: E731
        torso = length(self.torso_length)
        scale_pair(xy, ok, J["l_hip"], J["r_hip"], width(self.hip_width))
        scale_pair(xy, ok, J["l_shoulder"], J["r_shoulder"], width(self.shoulder_width))
        upper, lower = length(self.limb_length), length(self.limb_length)
        for chain in ARMS:
            scale_chain(xy, ok, chain, upper, lower)
        upper, lower = length(self.limb_length), length(self.limb_length)
        for chain in LEGS:
            scale_chain(xy, ok, chain, upper, lower)
        hips, shoulders = _midpoint(xy, ok, J["l_hip"], J["r_hip"]), _midpoint(xy, ok, J["l_shoulder"], J["r_shoulder"])
        both = ~np.isnan(hips[:, 0]) & ~np.isnan(shoulders[:, 0])
        shift = np.where(both[:, None], (torso - 1.0) * (shoulders - hips), 0.0)
        xy[:, UPPER] += shift[:, None]
        return Track(track.video, track.track_id, track.frames, kp, track.boxes, track.labels, track.pose_mask,
                     track.occlusion, track.image_width, dict(track.meta), track.ego)


def scale_pair(xy: np.ndarray, ok: np.ndarray, a: int, b: int, factor: float) -> None:
    """Joints a and b moved to ``factor`` times their distance, about their midpoint, in place,
    in the frames where both are seen."""
    both = (ok[:, a] & ok[:, b])[:, None]
    mid = 0.5 * (xy[:, a] + xy[:, b])
    for j in (a, b):
        xy[:, j] = np.where(both, mid + factor * (xy[:, j] - mid), xy[:, j])


def scale_chain(xy: np.ndarray, ok: np.ndarray, chain, upper: float, lower: float) -> None:
    """A limb's two segments scaled in place (``upper`` from the root, ``lower`` from the middle
    joint); the end joint follows the middle one. Frames where a joint is missing keep it."""
    root, mid, end = chain
    d_upper = np.where((ok[:, root] & ok[:, mid])[:, None], (upper - 1.0) * (xy[:, mid] - xy[:, root]), 0.0)
    d_lower = np.where((ok[:, mid] & ok[:, end])[:, None], (lower - 1.0) * (xy[:, end] - xy[:, mid]), 0.0)
    xy[:, mid] += d_upper
    xy[:, end] += d_upper + d_lower


def _midpoint(xy, ok, a, b):
    return np.where((ok[:, a] & ok[:, b])[:, None], 0.5 * (xy[:, a] + xy[:, b]), np.nan)
