"""Attach pose detections to annotated tracks by box overlap, frame by frame."""

from __future__ import annotations

import numpy as np

from pedstate.tracks.detections import Detection
from pedstate.tracks.track import Track


def iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pairwise IoU of (N, 4) and (M, 4) xyxy boxes -> (N, M).

    Example:
        >>> iou(np.array([[0, 0, 2, 2]]), np.array([[1, 0, 3, 2], [5, 5, 6, 6]])).round(3)
        array([[0.333, 0.   ]])
    """
    return iou_each(a[:, None, :], b[None, :, :])


def iou_each(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """IoU of xyxy boxes ``a[..., :]`` and ``b[..., :]`` element by element (broadcast)."""
    lt, rb = np.maximum(a[..., :2], b[..., :2]), np.minimum(a[..., 2:], b[..., 2:])
    inter = np.prod(np.clip(rb - lt, 0, None), axis=-1)
    area = lambda x: np.prod(x[..., 2:] - x[..., :2], axis=-1)  # noqa: E731
    return inter / (area(a) + area(b) - inter + 1e-9)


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


def attach_poses(tracks: list[Track], detections: list[Detection], min_iou: float = 0.3,
                 detector_boxes: bool = False) -> dict:
    """Fill ``keypoints`` and ``pose_mask`` of the tracks of one video in place (and, with
    ``detector_boxes``, their boxes with the matched detections' boxes).

    Per frame, pairs are taken greedily by descending IoU so a detection serves at most
    one track. Returns counts of matched / missing frames and unused detections.
    """
    matched = 0
    if tracks and detections:
        # every (track, step) slot of the video against every detection of the same frame
        owner = np.concatenate([np.full(len(t), i) for i, t in enumerate(tracks)])
        step = np.concatenate([np.arange(len(t)) for t in tracks])
        frames = np.concatenate([t.frames for t in tracks])
        boxes = np.concatenate([t.boxes for t in tracks])
        det_frame = np.array([d.frame for d in detections], np.int64)
        by_frame = np.argsort(det_frame, kind="stable")
        lo = np.searchsorted(det_frame[by_frame], frames, "left")
        n = np.searchsorted(det_frame[by_frame], frames, "right") - lo
        slot = np.repeat(np.arange(len(frames)), n)  # slot i pairs with by_frame[lo[i]:lo[i] + n[i]]
        det = by_frame[np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n) + np.repeat(lo, n)]
        ious = iou_each(boxes[slot], np.stack([d.box for d in detections])[det])
        keep = ious >= min_iou
        slot, det, ious = slot[keep], det[keep], ious[keep]
        # slots and detections belong to one frame each, so one greedy pass over all frames at
        # once, frame by frame in order of descending overlap, equals a pass per frame
        order = np.lexsort((-ious, frames[slot]))
        used_slot, used_det = np.zeros(len(frames), bool), np.zeros(len(detections), bool)
        for s_, d_ in zip(slot[order].tolist(), det[order].tolist()):
            if not used_slot[s_] and not used_det[d_]:
                used_slot[s_] = used_det[d_] = True
                track = tracks[owner[s_]]
                track.keypoints[step[s_]] = detections[d_].keypoints
                track.pose_mask[step[s_]] = True
                if detector_boxes:
                    track.boxes[step[s_]] = detections[d_].box
                matched += 1
    total = sum(len(tr) for tr in tracks)
    return {"frames": total, "matched": matched, "missing": total - matched,
            "detections": len(detections), "unused_detections": len(detections) - matched}
