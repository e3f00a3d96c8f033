"""Attach pose detections to annotated tracks by box overlap, frame by frame."""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from pedstate.tracks.alphapose import Detection
from pedstate.tracks.track import Track


def iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pairwise IoU of (N, 4) and (M, 4) xyxy boxes -> (N, M).

    Example:
        >>> iou(np.array([[0, 0, 2, 2]]), np.array([[1, 0, 3, 2], [5, 5, 6, 6]])).round(3)
        array([[0.333, 0.   ]])
    """
    lt = np.maximum(a[:, None, :2], b[None, :, :2])
    rb = np.minimum(a[:, None, 2:], b[None, :, 2:])
    inter = np.prod(np.clip(rb - lt, 0, None), axis=-1)
    area = lambda x: np.prod(x[:, 2:] - x[:, :2], axis=-1)  # noqa: E731
    return inter / (area(a)[:, None] + area(b)[None, :] - inter + 1e-9)


def greedy_pairs(overlap: np.ndarray, min_iou: float) -> tuple[np.ndarray, np.ndarray]:
    """Rows and columns paired greedily by descending overlap, each used at most once.

    Example:
        >>> greedy_pairs(np.array([[0.9, 0.8], [0.85, 0.1]]), 0.3)
        (array([0]), array([0]))
    """
    rows, cols = np.nonzero(overlap >= min_iou)
    order = np.argsort(-overlap[rows, cols], kind="stable")
    used_r, used_c, out_r, out_c = set(), set(), [], []
    for r, c in zip(rows[order], cols[order]):  # only candidate pairs: a handful per frame
        if r not in used_r and c not in used_c:
            used_r.add(r), used_c.add(c), out_r.append(r), out_c.append(c)
    return np.array(out_r, int), np.array(out_c, int)


def attach_poses(tracks: list[Track], detections: list[Detection], min_iou: float = 0.3) -> dict:
    """Fill ``keypoints`` and ``pose_mask`` of the tracks of one video in place.

    Per frame, pairs are taken greedily by descending IoU so a detection serves at most
    one track. Returns counts of matched / missing frames and unused detections.
    """
    by_frame: dict[int, list[Detection]] = defaultdict(list)
    for d in detections:
        by_frame[d.frame].append(d)
    matched = 0
    if tracks and by_frame:
        # all (track, step) slots of the video, grouped by frame
        owner = np.concatenate([np.full(len(t), i) for i, t in enumerate(tracks)])
        step = np.concatenate([np.arange(len(t)) for t in tracks])
        frames = np.concatenate([t.frames for t in tracks])
        boxes = np.concatenate([t.boxes for t in tracks])
        order = np.argsort(frames, kind="stable")
        uniq, starts = np.unique(frames[order], return_index=True)
        for frame, idx in zip(uniq, np.split(order, starts[1:])):
            dets = by_frame.get(int(frame))
            if not dets:
                continue
            r, c = greedy_pairs(iou(boxes[idx], np.stack([d.box for d in dets])), min_iou)
            for o, d in zip(idx[r], c):
                track = tracks[owner[o]]
                track.keypoints[step[o]] = dets[d].keypoints
                track.pose_mask[step[o]] = True
            matched += len(r)
    total = sum(len(tr) for tr in tracks)
    return {"frames": total, "matched": matched, "missing": total - matched,
            "detections": len(detections), "unused_detections": len(detections) - matched}
