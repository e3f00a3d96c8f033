"""Attach pose detections to annotated tracks by box overlap, frame by frame."""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from pedstate.tracks.alphapose import Detection
from pedstate.tracks.track import Track


def iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pairwise IoU of (N, 4) and (M, 4) xyxy boxes -> (N, M)."""
    lt = np.maximum(a[:, None, :2], b[None, :, :2])
    rb = np.minimum(a[:, None, 2:], b[None, :, 2:])
    inter = np.prod(np.clip(rb - lt, 0, None), axis=-1)
    area = lambda x: np.prod(x[:, 2:] - x[:, :2], axis=-1)  # noqa: E731
    return inter / (area(a)[:, None] + area(b)[None, :] - inter + 1e-9)


def attach_poses(tracks: list[Track], detections: list[Detection], min_iou: float = 0.3) -> dict:
    """Fill ``keypoints`` and ``pose_mask`` of the tracks of one video in place.

    Per frame, pairs are taken greedily by descending IoU so a detection serves at most
    one track. Returns counts of matched / missing frames and unused detections.
    """
    by_frame: dict[int, list[Detection]] = defaultdict(list)
    for d in detections:
        by_frame[d.frame].append(d)
    slots: dict[int, list[tuple[Track, int]]] = defaultdict(list)
    for track in tracks:
        for t, frame in enumerate(track.frames):
            slots[int(frame)].append((track, t))
    matched = 0
    for frame, owners in slots.items():
        dets = by_frame.get(frame)
        if not dets:
            continue
        overlap = iou(np.stack([tr.boxes[t] for tr, t in owners]),
                      np.stack([d.box for d in dets]))
        order = np.dstack(np.unravel_index(np.argsort(-overlap, axis=None), overlap.shape))[0]
        used_o, used_d = set(), set()
        for o, d in order:
            if overlap[o, d] < min_iou:
                break
            if o in used_o or d in used_d:
                continue
            used_o.add(o), used_d.add(d)
            track, t = owners[o]
            track.keypoints[t] = dets[d].keypoints
            track.pose_mask[t] = True
            matched += 1
    total = sum(len(tr) for tr in tracks)
    return {"frames": total, "matched": matched, "missing": total - matched,
            "detections": len(detections), "unused_detections": len(detections) - matched}
