"""The earlier linking of detections without ids: frame to frame, greedy by box overlap.

Not used to predict (that is ``pedstate.tracks.linking.link_detections``): kept as the baseline
that ``pedstate.tracks.link_quality`` measures the assignment linking against on real detections.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from pedstate.tracks.detections import Detection
from pedstate.tracks.linking import members_to_tracks
from pedstate.tracks.matching import greedy_pairs, iou
from pedstate.tracks.track import Track


def link_greedy(detections: list[Detection], min_iou: float = 0.3, max_gap: int = 0,
                video: str = "video", image_width: float = 1920.0) -> list[Track]:
    """The earlier linking: each track continued by the detection overlapping its last box most
    (greedy by descending IoU, at least ``min_iou``), ended after ``max_gap`` frames without one.

    Example:
        >>> kp = np.zeros((17, 3), np.float32)
        >>> dets = [Detection(f, np.array([10 + f, 0, 30 + f, 60], np.float32), kp) for f in range(5)]
        >>> dets += [Detection(f, np.array([500, 0, 520, 60], np.float32), kp) for f in range(2, 5)]
        >>> [(t.track_id, len(t)) for t in link_greedy(dets)]
        [('0', 5), ('1', 3)]
    """
    by_frame: dict[int, list[Detection]] = defaultdict(list)
    for d in detections:
        by_frame[d.frame].append(d)
    members: list[list[Detection]] = []  # per track, its detections in frame order
    alive: list[int] = []  # indices into members
    for frame in sorted(by_frame):
        dets = by_frame[frame]
        alive = [k for k in alive if frame - members[k][-1].frame <= max_gap + 1]
        used = np.zeros(len(dets), bool)
        if alive:
            last = np.stack([members[k][-1].box for k in alive])
            r, c = greedy_pairs(iou(last, np.stack([d.box for d in dets])), min_iou)
            for k, j in zip(r, c):
                members[alive[k]].append(dets[j])
            used[c] = True
        for j in np.flatnonzero(~used):
            alive.append(len(members))
            members.append([dets[j]])
    return members_to_tracks(members, video, image_width)
