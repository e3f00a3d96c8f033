"""Statistics of a written dataset, computed from the files alone (as a reader sees them).

Used by the CLI and the tests to check the generated default against JAAD's own figures
(DESIGN.md): ~85% walking frames, ~25% of tracks with a walk/stand transition, tracks of tens to
hundreds of frames, box heights ~30-500 px.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from collections import defaultdict
from pathlib import Path

import numpy as np

LOW_CONF = 0.3


def _iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """IoU of boxes a (N,4) and b (M,4), xyxy."""
    x0 = np.maximum(a[:, None, 0], b[None, :, 0])
    y0 = np.maximum(a[:, None, 1], b[None, :, 1])
    x1 = np.minimum(a[:, None, 2], b[None, :, 2])
    y1 = np.minimum(a[:, None, 3], b[None, :, 3])
    inter = np.clip(x1 - x0, 0, None) * np.clip(y1 - y0, 0, None)
    area = lambda r: (r[:, 2] - r[:, 0]) * (r[:, 3] - r[:, 1])  # noqa: E731
    return inter / (area(a)[:, None] + area(b)[None, :] - inter + 1e-9)


def dataset_stats(directory) -> dict:
    d = Path(directory)
    lengths, heights, n_trans, tracks_trans, walk, frames = [], [], 0, 0, 0, 0
    occl = defaultdict(int)
    gestures = 0
    kp_conf, kp_inside, det_scores, matched, n_ped_boxes = [], [], [], 0, 0
    videos = sorted((d / "annotations").glob("video_*.xml"))
    for xml in videos:
        root = ET.parse(xml).getroot()
        W = float(root.findtext("meta/task/original_size/width"))
        H = float(root.findtext("meta/task/original_size/height"))
        by_frame = defaultdict(list)
        for tr in root.iter("track"):
            boxes = tr.findall("box")
            for b in boxes:
                by_frame[int(b.get("frame"))].append([float(b.get(k)) for k in ("xtl", "ytl", "xbr", "ybr")])
            if tr.get("label") != "pedestrian":
                continue
            act = [b.find('attribute[@name="action"]').text for b in boxes]
            c = sum(x != y for x, y in zip(act[:-1], act[1:]))
            n_trans += c
            tracks_trans += c > 0
            lengths.append(len(boxes))
            walk += act.count("walking")
            frames += len(act)
            for b in boxes:
                heights.append(float(b.get("ybr")) - float(b.get("ytl")))
                occl[b.find('attribute[@name="occlusion"]').text] += 1
                gestures += b.find('attribute[@name="hand_gesture"]').text != "__undefined__"
        dets = json.loads((d / "poses" / "alphapose" / f"{xml.stem}.json").read_text())
        det_by_frame = defaultdict(list)
        for det in dets:
            kp = np.asarray(det["keypoints"], float).reshape(17, 3)
            kp_conf.append(kp[:, 2])
            kp_inside.append((kp[:, 0] >= 0) & (kp[:, 0] < W) & (kp[:, 1] >= 0) & (kp[:, 1] < H))
            det_scores.append(det["score"])
            x, y, w, h = det["box"]
            det_by_frame[int(det["image_id"].split(".")[0])].append([x, y, x + w, y + h])
        for f, boxes in by_frame.items():
            n_ped_boxes += len(boxes)
            if f in det_by_frame:
                iou = _iou(np.array(boxes), np.array(det_by_frame[f]))
                matched += int((iou.max(1) > 0.5).sum())
    lengths, heights = np.array(lengths), np.array(heights)
    conf = np.concatenate(kp_conf) if kp_conf else np.zeros(0)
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
        "detections": len(det_scores),
        "box_detection_rate": matched / max(n_ped_boxes, 1),
        "low_conf_joint_fraction": float((conf < LOW_CONF).mean()) if len(conf) else 0.0,
        "keypoints_inside_fraction": float(np.concatenate(kp_inside).mean()) if kp_inside else 0.0,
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
