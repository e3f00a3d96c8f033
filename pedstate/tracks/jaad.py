"""JAAD annotations (CVAT XML, as the public JAAD repository ships them) -> tracks.

Only behaviour tracks are read: label "pedestrian" with an ``action`` attribute. Tracks
labelled "ped" / "people" carry no behaviour and are skipped. Poses are attached later
(``pedstate.tracks.matching``); here every frame starts with a missing pose.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from pedstate.tracks.errors import InputError
from pedstate.tracks.keypoints import NUM_JOINTS
from pedstate.tracks.track import LABELS, OCCLUSION, UNKNOWN, Track

SPLITS = ("default", "all_videos", "high_visibility")


def read_split(root: str | Path, split: str, subset: str) -> list[str]:
    """Video names of ``split_ids/<split>/<subset>.txt``."""
    path = Path(root) / "split_ids" / split / f"{subset}.txt"
    if not path.is_file():
        raise InputError(path, f"split {split!r}/{subset!r}", "split file not found",
                         f"data.split must be one of {SPLITS} under {Path(root) / 'split_ids'}")
    return [line.strip() for line in path.read_text().splitlines() if line.strip()]


def read_video(path: str | Path, *, strict: bool = True) -> tuple[list[Track], dict]:
    """Behaviour tracks of one annotation file, and counts of what was skipped."""
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as err:
        raise InputError(path, f"line {err.position[0]}", f"malformed XML ({err})",
                         "re-download the annotation file") from None
    video = root.findtext("meta/task/name") or path.stem
    width = float(root.findtext("meta/task/original_size/width") or 1920)
    skipped = {"unknown_action": 0, "bad_box": 0}
    tracks = []
    for t_index, node in enumerate(root.iter("track")):
        if node.get("label") != "pedestrian":
            continue
        rows = []
        for box in node.iter("box"):
            attrs = {a.get("name"): (a.text or "") for a in box.iter("attribute")}
            entry = f"track {t_index} ({attrs.get('id', '?')}) frame {box.get('frame')}"
            try:
                frame = int(box.get("frame"))
                xyxy = [float(box.get(k)) for k in ("xtl", "ytl", "xbr", "ybr")]
            except (TypeError, ValueError):
                raise InputError(path, entry, "box without numeric frame/xtl/ytl/xbr/ybr") from None
            action = attrs.get("action")
            if action is None:
                break  # not a behaviour track
            label = LABELS.get(action)
            if label is None:
                if strict:
                    raise InputError(path, entry, f"unknown action {action!r}",
                                     f"expected one of {sorted(LABELS)}, or set data.strict=false to skip")
                skipped["unknown_action"] += 1
                label = UNKNOWN
            if not np.all(np.isfinite(xyxy)) or xyxy[2] <= xyxy[0] or xyxy[3] <= xyxy[1]:
                if strict:
                    raise InputError(path, entry, f"zero-size, inverted or non-finite box {xyxy}",
                                     "fix the box or set data.strict=false to skip it")
                skipped["bad_box"] += 1
                continue
            occ = OCCLUSION.get(attrs.get("occlusion", "none"), 0)
            rows.append((frame, *xyxy, label, occ, attrs.get("id", f"track{t_index}")))
        if not rows:
            continue
        rows.sort(key=lambda r: r[0])
        frames = np.array([r[0] for r in rows])
        if np.any(np.diff(frames) == 0):
            raise InputError(path, f"track {rows[0][7]}", "duplicate frame ids",
                             "each frame may hold one box per track")
        T = len(rows)
        tracks.append(Track(
            video=video, track_id=rows[0][7], frames=frames,
            keypoints=np.zeros((T, NUM_JOINTS, 3), np.float32),
            boxes=np.array([r[1:5] for r in rows], np.float32),
            labels=np.array([r[5] for r in rows], np.int8),
            pose_mask=np.zeros(T, bool),
            occlusion=np.array([r[6] for r in rows], np.int8),
            image_width=width,
        ))  # fmt: skip
    return tracks, skipped


def read_vehicle(root: str | Path, video: str) -> dict[int, str] | None:
    """Ego-vehicle action per frame from annotations_vehicle/, or None where absent."""
    path = Path(root) / "annotations_vehicle" / f"{video}_vehicle.xml"
    if not path.is_file():
        return None
    try:
        return {int(f.get("id")): f.get("action") for f in ET.parse(path).getroot().iter("frame")}
    except (ET.ParseError, TypeError, ValueError) as err:
        raise InputError(path, "vehicle_info", f"malformed vehicle annotation ({err})") from None
