"""Statistics of a written dataset, computed from the files alone (as a reader sees them).

Used by the CLI and the tests to check the generated default against JAAD's own figures
(DESIGN.md): ~85% walking frames, ~25% of tracks with a walk/stand transition, tracks of tens to
hundreds of frames, box heights ~30-500 px, and the ego-vehicle actions of annotations_vehicle/
(JAAD, all frames: 48% decelerating, 32% accelerating, 14% stopped).
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from collections import defaultdict
from pathlib import Path

import numpy as np

LOW_CONF = 0.3


def _matched(boxes: np.ndarray, bframes: np.ndarray, dets: np.ndarray, dframes: np.ndarray) -> int:
    """How many annotation boxes have a detection of IoU > 0.5 in the same frame."""
    if len(boxes) == 0 or len(dets) == 0:
        return 0
    order = np.argsort(dframes, kind="stable")
    dets, dframes = dets[order], dframes[order]
    lo = np.searchsorted(dframes, bframes, "left")
    hi = np.searchsorted(dframes, bframes, "right")
    k = int((hi - lo).max())
    if k == 0:
        return 0
    idx = lo[:, None] + np.arange(k)[None]
    valid = idx < hi[:, None]
    cand = dets[np.minimum(idx, len(dets) - 1)]  # (N, k, 4)
    a = boxes[:, None, :]
    iw = np.clip(np.minimum(a[..., 2], cand[..., 2]) - np.maximum(a[..., 0], cand[..., 0]), 0, None)
    ih = np.clip(np.minimum(a[..., 3], cand[..., 3]) - np.maximum(a[..., 1], cand[..., 1]), 0, None)
    inter = iw * ih
    area = lambda r: (r[..., 2] - r[..., 0]) * (r[..., 3] - r[..., 1])  # noqa: E731
    iou = inter / (area(a) + area(cand) - inter + 1e-9)
    return int(((iou > 0.5) & valid).any(1).sum())


def dataset_stats(directory) -> dict:
    d = Path(directory)
    lengths, heights, n_trans, tracks_trans, walk, frames = [], [], 0, 0, 0, 0
    occl = defaultdict(int)
    gestures = 0
    kp_all, det_scores, matched, n_boxes = [], [], 0, 0
    inside = []
    ego = defaultdict(int)
    videos = sorted((d / "annotations").glob("video_*.xml"))
    for xml in videos:
        root = ET.parse(xml).getroot()
        W = float(root.findtext("meta/task/original_size/width"))
        H = float(root.findtext("meta/task/original_size/height"))
        all_boxes, all_frames = [], []
        for tr in root.iter("track"):
            beh = tr.get("label") == "pedestrian"
            act = []
            for b in tr.iter("box"):
                box = [float(b.get(k)) for k in ("xtl", "ytl", "xbr", "ybr")]
                all_boxes.append(box)
                all_frames.append(int(b.get("frame")))
                if beh:
                    at = {a.get("name"): a.text for a in b}
                    act.append(at["action"])
                    heights.append(box[3] - box[1])
                    occl[at["occlusion"]] += 1
                    gestures += at["hand_gesture"] != "__undefined__"
            if beh:
                c = sum(x != y for x, y in zip(act[:-1], act[1:]))
                n_trans += c
                tracks_trans += c > 0
                lengths.append(len(act))
                walk += act.count("walking")
                frames += len(act)
        for f in ET.parse(d / "annotations_vehicle" / f"{xml.stem}_vehicle.xml").getroot().iter("frame"):
            ego[f.get("action")] += 1
        dets = json.loads((d / "poses" / "alphapose" / f"{xml.stem}.json").read_text())
        if dets:
            kp = np.array([x["keypoints"] for x in dets], float).reshape(-1, 17, 3)
            kp_all.append(kp[..., 2].ravel())
            inside.append(((kp[..., 0] >= 0) & (kp[..., 0] < W) & (kp[..., 1] >= 0) & (kp[..., 1] < H)).ravel())
            det_scores += [x["score"] for x in dets]
            xywh = np.array([x["box"] for x in dets], float)
            dbox = np.c_[xywh[:, :2], xywh[:, :2] + xywh[:, 2:]]
            dfr = np.array([int(x["image_id"].split(".")[0]) for x in dets])
            matched += _matched(np.array(all_boxes), np.array(all_frames), dbox, dfr)
        n_boxes += len(all_boxes)
    lengths, heights = np.array(lengths), np.array(heights)
    conf = np.concatenate(kp_all) if kp_all else np.zeros(0)
    pct = lambda x, q: [float(v) for v in np.percentile(x, q)] if len(x) else []  # noqa: E731
    return {
        "videos": len(videos),
        "tracks": int(len(lengths)),
        "frames": int(frames),
        "walking_fraction": walk / max(frames, 1),
        "transitions": int(n_trans),
        "transition_track_fraction": tracks_trans / max(len(lengths), 1),
        "track_length_pct": dict(zip(("min", "p10", "p50", "p90", "max"), pct(lengths, [0, 10, 50, 90, 100]))),
        "short_track_fraction": float((lengths <= 60).mean()) if len(lengths) else 0.0,
        "box_height_pct": dict(zip(("p1", "p5", "p50", "p95", "p99"), pct(heights, [1, 5, 50, 95, 99]))),
        "occlusion": {k: occl[k] / max(frames, 1) for k in ("none", "part", "full")},
        "gesture_fraction": gestures / max(frames, 1),
        "ego_actions": {k: ego[k] / max(sum(ego.values()), 1) for k in ("decelerating", "accelerating", "stopped",
                                                                         "moving_slow", "moving_fast")},
        "detections": len(det_scores),
        "box_detection_rate": matched / max(n_boxes, 1),
        "low_conf_joint_fraction": float((conf < LOW_CONF).mean()) if len(conf) else 0.0,
        "keypoints_inside_fraction": float(np.concatenate(inside).mean()) if inside else 0.0,
        "det_score_pct": dict(zip(("p5", "p50", "p95"), pct(det_scores, [5, 50, 95]))),
    }


def format_stats(s: dict) -> str:
    """A small two-column table."""
    rows = []
    for k, v in s.items():
        if isinstance(v, dict):
            v = "  ".join(f"{a}={b:.3g}" if isinstance(b, float) else f"{a}={b}" for a, b in v.items())
        elif isinstance(v, float):
            v = f"{v:.3f}"
        rows.append((k, str(v)))
    w = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{w}}  {v}" for k, v in rows)
