"""The track: one pedestrian over time, the unit every later stage works on."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pedstate.tracks.keypoints import FLIP_PERM, NUM_JOINTS

WALKING, STANDING, UNKNOWN = 1, 0, -1
LABELS = {"walking": WALKING, "standing": STANDING}
OCCLUSION = {"none": 0, "part": 1, "full": 2}
MAX_COORD = 1e6  # pixels; far beyond any camera, small enough that squares stay finite
# JAAD annotations_vehicle/ actions of the ego car.
EGO = {"stopped": 0, "moving_slow": 1, "moving_fast": 2, "decelerating": 3, "accelerating": 4}
# In every cache key of parsed tracks (``pedstate.cache.file_key``): bump the version whenever
# what the readers produce changes.
PARSER_TAG = "pedstate-tracks v2"
PER_FRAME = ("frames", "boxes", "labels", "occlusion", "ego")


def track_name(value: str) -> str:
    """Track ids as ``predict`` writes them: "1", "1.0" and " 1" are all track "1".

    >>> track_name("1.0"), track_name(" 7 "), track_name("ped_3")
    ('1', '7', 'ped_3')
    """
    value = value.strip()
    try:
        number = float(value)
    except ValueError:
        return value
    return str(int(number)) if number.is_integer() else value


def guard_keypoints(kp: np.ndarray) -> np.ndarray:
    """(..., 17, 3) keypoints made safe for feature extraction: the input, or a repaired copy.

    A joint with a non-finite coordinate or confidence becomes missing (all zero); coordinates
    beyond any real image are clipped; confidences are clipped to [0, 1]. One cheap check first,
    since clean input is the common case (the online estimator calls this every frame).

    Example:
        >>> kp = np.zeros((1, 17, 3), np.float32); kp[0, 3] = [np.nan, 5.0, 0.9]
        >>> guard_keypoints(kp)[0, 3].tolist()
        [0.0, 0.0, 0.0]
    """
    xy, conf = kp[..., :2], kp[..., 2]
    if kp.size == 0 or (np.abs(xy).max() <= MAX_COORD and conf.min() >= 0.0 and conf.max() <= 1.0):
        return kp  # NaN fails every comparison, so it never takes this exit
    kp = kp.copy()
    bad = ~np.isfinite(kp).all(axis=-1)
    kp[bad] = 0.0
    np.clip(kp[..., :2], -MAX_COORD, MAX_COORD, out=kp[..., :2])
    np.clip(kp[..., 2], 0.0, 1.0, out=kp[..., 2])
    return kp


@dataclass
class Track:
    """One pedestrian over consecutive frames.

    Arrays share the leading time axis T:
      frames    (T,) int64    frame numbers, strictly increasing
      keypoints (T, 17, 3)    COCO-17 x, y (pixels) and confidence in [0, 1]; a missing
                              joint has confidence 0 and finite coordinates
      boxes     (T, 4)        xtl, ytl, xbr, ybr in pixels
      labels    (T,) int8     WALKING=1, STANDING=0, UNKNOWN=-1 (not trained or scored)
      pose_mask (T,) bool     a pose was matched to the box in this frame
      occlusion (T,) int8     0 none, 1 part, 2 full
      ego       (T,) int8     ego-vehicle state (``EGO`` codes), -1 where unknown
    """

    video: str
    track_id: str
    frames: np.ndarray
    keypoints: np.ndarray
    boxes: np.ndarray
    labels: np.ndarray
    pose_mask: np.ndarray
    occlusion: np.ndarray = None  # type: ignore[assignment]
    image_width: float = 1920.0
    meta: dict = field(default_factory=dict)
    ego: np.ndarray = None  # type: ignore[assignment]

    def __post_init__(self):
        T = len(self.frames)
        self.frames = np.asarray(self.frames, dtype=np.int64)
        self.keypoints = np.asarray(self.keypoints, dtype=np.float32).reshape(T, NUM_JOINTS, 3)
        self.boxes = np.array(self.boxes, dtype=np.float32).reshape(T, 4)  # a copy: clipped below
        self.labels = np.asarray(self.labels, dtype=np.int8).reshape(T)
        self.pose_mask = np.asarray(self.pose_mask, dtype=bool).reshape(T)
        if self.occlusion is None:
            self.occlusion = np.zeros(T, dtype=np.int8)
        self.occlusion = np.asarray(self.occlusion, dtype=np.int8).reshape(T)
        self.ego = np.full(T, -1, np.int8) if self.ego is None else np.asarray(self.ego, np.int8).reshape(T)
        self._guard()

    def _guard(self) -> None:
        """No NaN ever reaches the features (see ``guard_keypoints``); boxes must be finite."""
        self.keypoints = guard_keypoints(self.keypoints)
        if not np.isfinite(self.boxes).all():
            t = int(np.flatnonzero(~np.isfinite(self.boxes).all(axis=1))[0])
            raise ValueError(f"track {self.key}: non-finite box at frame {self.frames[t]}: {self.boxes[t].tolist()}")
        np.clip(self.boxes, -MAX_COORD, MAX_COORD, out=self.boxes)

    def __len__(self) -> int:
        return len(self.frames)

    @property
    def heights(self) -> np.ndarray:
        """(T,) box height per frame, pixels."""
        return self.boxes[:, 3] - self.boxes[:, 1]

    @property
    def key(self) -> str:
        return f"{self.video}/{self.track_id}"

    def flipped(self) -> Track:
        """The mirror image: x -> width - x, and left/right joints swapped."""
        kp = self.keypoints[:, FLIP_PERM].copy()
        kp[..., 0] = self.image_width - kp[..., 0]
        boxes = self.boxes.copy()
        boxes[:, [0, 2]] = self.image_width - self.boxes[:, [2, 0]]
        return Track(
            self.video, self.track_id + "~flip", self.frames, kp, boxes, self.labels,
            self.pose_mask, self.occlusion, self.image_width, dict(self.meta), self.ego,
        )  # fmt: skip


def pack(tracks: list[Track], **extra: np.ndarray) -> dict[str, np.ndarray]:
    """Tracks (poses left out: they are attached after loading) -> flat arrays, for ``ArrayCache``.

    >>> t = Track("v", "1b", [3, 4], np.zeros((2, 17, 3)), [[0, 0, 1, 2]] * 2, [1, 0], [False] * 2)
    >>> [(u.key, u.frames.tolist(), u.labels.tolist()) for u in unpack(pack([t]))]
    [('v/1b', [3, 4], [1, 0])]
    """
    lengths = np.array([len(t) for t in tracks], np.int64)
    out = {"video": np.array([t.video for t in tracks], dtype=str), "track_id": np.array([t.track_id for t in tracks], dtype=str),
           "image_width": np.array([t.image_width for t in tracks], np.float64),
           "offsets": np.concatenate([[0], np.cumsum(lengths)])}  # fmt: skip
    for name in PER_FRAME:
        parts = [getattr(t, name) for t in tracks]
        out[name] = np.concatenate(parts) if parts else np.zeros((0, 4) if name == "boxes" else 0)
    return {**out, **extra}


def unpack(arrays: dict[str, np.ndarray]) -> list[Track]:
    o = arrays["offsets"]
    return [Track(str(v), str(k), arrays["frames"][a:b], np.zeros((b - a, NUM_JOINTS, 3), np.float32),
                  arrays["boxes"][a:b], arrays["labels"][a:b].copy(), np.zeros(b - a, bool),
                  arrays["occlusion"][a:b], float(w), ego=arrays["ego"][a:b])
            for v, k, w, a, b in zip(arrays["video"], arrays["track_id"], arrays["image_width"], o[:-1], o[1:])]
