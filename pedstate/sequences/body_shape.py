"""Training copies of tracks with another apparent build: no class information in body shape.

How far apart the hip and shoulder keypoints look, and how long the limbs and the torso are,
depends on the person and on where a pose estimator puts those points (joint centres in motion
capture, the body's outline in COCO annotations), not on whether the person walks. A model can
still learn them as a cue when they go with the view or the class in its training data, and
then fails on the next camera or estimator. Each copy here redraws them for a whole track:
hip and shoulder keypoints moved towards or away from their midpoints (the legs and arms stay:
an estimator's convention), the limbs and the torso lengthened or shortened (the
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

from pedstate.errors import InputError
from pedstate.tracks.perturb import HIPS, SHOULDERS, limbs_scaled, spread, torso_scaled
from pedstate.tracks.track import Track


@dataclass
class BodyShape:
    """One random build per call: factors drawn log-uniform in the width ranges, and
    ``exp(N(0, sd))`` for the lengths (every limb segment alike). ``copies``: how
    many reshaped copies of each training track the data module keeps beside it."""

    copies: int = 2
    hip_width: tuple[float, float] = (0.6, 1.6)
    shoulder_width: tuple[float, float] = (0.65, 1.5)
    limb_length: float = 0.08
    torso_length: float = 0.08

    def __post_init__(self):
        if isinstance(self.copies, bool) or not isinstance(self.copies, int) or self.copies < 1:
            raise InputError("config", "loader",
                             f"loader.body_shape.copies must be a positive integer, got {self.copies!r}",
                             "e.g. loader.body_shape.copies=2")
        self.hip_width, self.shoulder_width = tuple(self.hip_width), tuple(self.shoulder_width)
        for name in ("hip_width", "shoulder_width"):
            lo, hi = getattr(self, name)
            if not 0 < lo <= hi:
                raise InputError("config", "loader",
                                 f"loader.body_shape.{name} must be [low, high] with 0 < low <= high, got {[lo, hi]}",
                                 f"e.g. loader.body_shape.{name}=[0.8,1.2]")
        for name in ("limb_length", "torso_length"):
            if not 0 <= getattr(self, name) < 1:
                raise InputError("config", "loader", f"loader.body_shape.{name} must be a standard deviation in [0, 1)",
                                 f"e.g. loader.body_shape.{name}=0.05")

    def __call__(self, track: Track, rng: np.random.Generator) -> Track:
        """The track with one random build: the robustness report's width, limb and torso
        rules (``pedstate.tracks.perturb``) at drawn sizes."""
        width = lambda r: float(np.exp(rng.uniform(np.log(r[0]), np.log(r[1]))))  # noqa: E731
        length = lambda sd: float(np.exp(rng.normal(0.0, sd))) if sd else 1.0  # noqa: E731
        kp = spread(track.keypoints.astype(np.float64), HIPS, width(self.hip_width))
        kp = spread(kp, SHOULDERS, width(self.shoulder_width))
        kp = torso_scaled(limbs_scaled(kp, length(self.limb_length)), length(self.torso_length))
        return Track(track.video, track.track_id, track.frames, kp, track.boxes, track.labels, track.pose_mask,
                     track.occlusion, track.image_width, dict(track.meta), track.ego)
