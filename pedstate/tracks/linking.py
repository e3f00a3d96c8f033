"""Detections without track ids -> tracks, linked online the way multi-object trackers do.

For pose output that has no tracker ids (COCO results, OpenPose, AlphaPose without
``--pose_track``), e.g. when predicting on new video. Labels are UNKNOWN.

Each frame, the detections are assigned one-to-one to the live tracks by
``scipy.optimize.linear_sum_assignment`` (the Hungarian method SORT-style trackers use),
maximising a similarity that combines

- the IoU of the detection's box with the track's box predicted at a constant velocity
  (the box centre moves on as it moved between the track's last two detections), and
- the keypoint similarity (COCO's OKS) of the detection's pose with the track's last pose,
  shifted by that predicted motion, scaled by the box area.

A track missed by the detector for up to ``max_gap`` frames is continued when it is found
again (a restarted track would restart the model's recurrent state). Linking only ever looks
at past frames, so it runs online beside the estimator. The earlier frame-to-frame greedy
IoU linking is ``pedstate.tracks.greedy_linking``: the baseline that ``pedstate.link_quality`` measures
this one against.
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np

from pedstate.errors import InputError
from pedstate.tracks.detections import Detection
from pedstate.tracks.matching import iou
from pedstate.tracks.track import UNKNOWN, Track

# COCO's per-joint OKS constants (keypoint localisation spread, as a fraction of object scale).
OKS_SIGMAS = np.array([.26, .25, .25, .35, .35, .79, .79, .72, .72, .62, .62, 1.07, 1.07, .87, .87, .89, .89]) / 10
MIN_CONF = 0.05  # a joint below this confidence is missing


def oks(a: np.ndarray, b: np.ndarray, area: np.ndarray) -> np.ndarray:
    """Object keypoint similarity of poses (N, 17, 3) and (M, 17, 3), over the joints present in
    both, at the scale of ``area`` (N,) (pixels^2) -> (N, M) in [0, 1]; NaN where no joint is shared.

    Example:
        >>> kp = np.zeros((1, 17, 3)); kp[..., 2] = 1.0
        >>> moved = kp.copy(); moved[..., 0] += 5.0
        >>> oks(kp, np.concatenate([kp, moved]), np.array([100.0 * 200.0])).round(2)
        array([[1.  , 0.93]])
    """
    both = (a[:, None, :, 2] > MIN_CONF) & (b[None, :, :, 2] > MIN_CONF)
    d2 = np.sum((a[:, None, :, :2] - b[None, :, :, :2]) ** 2, axis=-1)
    e = d2 / (2.0 * np.maximum(area, 1.0)[:, None, None] * (2.0 * OKS_SIGMAS) ** 2)
    shared = both.sum(-1)
    return np.where(shared > 0, (np.exp(-e) * both).sum(-1) / np.maximum(shared, 1), np.nan)


@dataclass
class _Live:
    """A track being linked: its detections, its motion and a memory of its pose."""

    members: list[Detection]
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(2))  # pixels per frame
    pose: np.ndarray = None  # (17, 3): each joint where last seen, moved on with the track

    def __post_init__(self):
        self.pose = self.members[-1].keypoints.astype(np.float64)

    def shift(self, frame: int) -> np.ndarray:
        return self.velocity * (frame - self.members[-1].frame)

    def predicted_box(self, frame: int) -> np.ndarray:
        return self.members[-1].box + np.tile(self.shift(frame), 2)

    def predicted_keypoints(self, frame: int) -> np.ndarray:
        kp = self.pose.copy()
        kp[:, :2] += self.shift(frame)
        return kp

    def add(self, det: Detection) -> None:
        last, dt = self.members[-1], det.frame - self.members[-1].frame
        shared = (last.keypoints[:, 2] > MIN_CONF) & (det.keypoints[:, 2] > MIN_CONF)
        if shared.sum() >= 3:  # the joints' median motion: a detection of half the body moves its box, not them
            step = np.median(det.keypoints[shared, :2] - last.keypoints[shared, :2], axis=0) / dt
        else:
            step = ((det.box[:2] + det.box[2:]) - (last.box[:2] + last.box[2:])) / 2 / dt
        self.pose[:, :2] += self.velocity * dt
        seen = det.keypoints[:, 2] > MIN_CONF
        self.pose[seen] = det.keypoints[seen]
        # smoothed: one jittery detection must not throw the prediction across the image
        self.velocity = step if len(self.members) == 1 else 0.5 * self.velocity + 0.5 * step
        self.members.append(det)


def similarity(live: list[_Live], dets: list[Detection], frame: int, iou_weight: float = 0.5) -> np.ndarray:
    """(tracks, detections): ``iou_weight`` x IoU of the predicted box + the rest x OKS, or the
    IoU alone where the two poses share no joint."""
    pred = np.stack([t.predicted_box(frame) for t in live])
    boxes = np.stack([d.box for d in dets]).astype(np.float64)
    area = np.prod(pred[:, 2:] - pred[:, :2], axis=1)
    kp_sim = oks(np.stack([t.predicted_keypoints(frame) for t in live]), np.stack([d.keypoints for d in dets]), area)
    box_sim = iou(pred, boxes)
    return np.where(np.isnan(kp_sim), box_sim, iou_weight * box_sim + (1.0 - iou_weight) * np.nan_to_num(kp_sim))


def check_linking(max_gap, min_similarity, min_length) -> None:
    """The linking settings as ``python -m pedstate.predict`` (and evaluate) take them: ``max_gap``
    a whole number >= 0, ``min_similarity`` a number in [0, 1] (similarities are), ``min_length``
    a whole number >= 1. Anything else is an InputError naming the key: -1 or 5 would make every
    detection its own one-frame track without a word.

    >>> check_linking(12, 0.3, 1)
    >>> check_linking(-1, 0.3, 1)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pedstate.errors.InputError: config: max_gap: must be a whole number >= 0, got -1 ...
    """
    whole = lambda v: type(v) is int or (type(v) is float and v.is_integer())  # noqa: E731 (no bools, no text)
    number = lambda v: type(v) in (int, float) and math.isfinite(v)  # noqa: E731
    checks = [("max_gap", max_gap, whole(max_gap) and max_gap >= 0, "a whole number >= 0", "max_gap=12"),
              ("min_similarity", min_similarity, number(min_similarity) and 0 <= min_similarity <= 1,
               "a number in [0, 1]", "min_similarity=0.3"),
              ("min_length", min_length, whole(min_length) and min_length >= 1, "a whole number >= 1", "min_length=1")]
    for key, value, ok, what, example in checks:
        if not ok:
            raise InputError("config", key, f"must be {what}, got {value!r}", f"e.g. {example}")


def link_detections(detections: list[Detection], min_similarity: float = 0.3, max_gap: int = 12,
                    video: str = "video", image_width: float = 1920.0, iou_weight: float = 0.5,
                    min_length: int = 1) -> list[Track]:
    """Link each frame's detections one-to-one to the tracks seen in the last ``max_gap`` + 1 frames.

    A pair needs a ``similarity`` of at least ``min_similarity``; a detection left unassigned
    starts a new track. Tracks with fewer than ``min_length`` detections are dropped at the end
    (the default 1 keeps every detection; dropping needs the whole clip, so it is not online).

    Example: two walkers cross, one is missed at frame 4; each keeps its own track.
        >>> kp = np.zeros((17, 3), np.float32)
        >>> a = [Detection(f, np.array([10 + 9 * f, 0, 40 + 9 * f, 90], np.float32), kp) for f in range(10) if f != 4]
        >>> b = [Detection(f, np.array([100 - 9 * f, 0, 130 - 9 * f, 90], np.float32), kp) for f in range(10)]
        >>> [(t.track_id, bool(t.boxes[0, 0] < 50), len(t)) for t in link_detections(a + b)]
        [('0', True, 9), ('1', False, 10)]
    """
    check_linking(max_gap, min_similarity, min_length)
    kept = [m for m in link_members(detections, min_similarity, max_gap, iou_weight) if len(m) >= min_length]
    return members_to_tracks(kept, video, image_width)


def link_members(detections: list[Detection], min_similarity: float = 0.3, max_gap: int = 12,
                 iou_weight: float = 0.5) -> list[list[Detection]]:
    """``link_detections``' assignment itself: each track's detections (the input's own objects),
    in frame order, in the order the tracks started."""
    by_frame: dict[int, list[Detection]] = defaultdict(list)
    for d in detections:
        by_frame[d.frame].append(d)
    from scipy.optimize import linear_sum_assignment  # here, not at import: predict on tracked input skips scipy

    tracks: list[_Live] = []
    alive: list[int] = []  # indices into tracks
    for frame in sorted(by_frame):
        dets = by_frame[frame]
        alive = [k for k in alive if frame - tracks[k].members[-1].frame <= max_gap + 1]
        used = np.zeros(len(dets), bool)
        if alive:
            sim = similarity([tracks[k] for k in alive], dets, frame, iou_weight)
            rows, cols = linear_sum_assignment(sim, maximize=True)
            for r, c in zip(rows, cols):
                if sim[r, c] >= min_similarity:
                    tracks[alive[r]].add(dets[c])
                    used[c] = True
        for j in np.flatnonzero(~used):
            alive.append(len(tracks))
            tracks.append(_Live([dets[j]]))
    return [t.members for t in tracks]


def members_to_tracks(members: list[list[Detection]], video: str, image_width: float) -> list[Track]:
    """Each list of detections as one Track of ``video``: ids "0", "1", ... in the lists' order,
    labels UNKNOWN."""
    return [Track(video, str(i), np.array([d.frame for d in m]), np.stack([d.keypoints for d in m]),
                  np.stack([d.box for d in m]), np.full(len(m), UNKNOWN), np.ones(len(m), bool),
                  image_width=image_width)
            for i, m in enumerate(members)]
