"""JAAD annotations (CVAT XML, as the public JAAD repository ships them) -> tracks.

Only behaviour tracks are read: label "pedestrian" with an ``action`` attribute. Tracks
labelled "ped" / "people" carry no behaviour and are skipped. Poses are attached later
(``pedstate.tracks.matching``); here every frame starts with a missing pose. The ego
vehicle's state per frame (annotations_vehicle/) goes into ``Track.ego``.
"""

from __future__ import annotations

import logging
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from pedstate.cache import ArrayCache, file_key
from pedstate.errors import InputError
from pedstate.progress import show_progress
from pedstate.tracks.keypoints import NUM_JOINTS
from pedstate.tracks.track import EGO, LABELS, OCCLUSION, PARSER_TAG, UNKNOWN, Track, pack, unpack

log = logging.getLogger(__name__)
SPLITS = ("default", "all_videos", "high_visibility")
SUBSET_FILES = ("train", "val", "test")


def read_split(root: str | Path, split: str, subset: str) -> list[str]:
    """Video names of ``split_ids/<split>/<subset>.txt``."""
    path = Path(root) / "split_ids" / split / f"{subset}.txt"
    if not path.is_file():
        raise InputError(path, f"split {split!r}/{subset!r}", "split file not found",
                         f"data.split must be one of {SPLITS} and split files one of {SUBSET_FILES}, "
                         f"under {Path(root) / 'split_ids'}")
    return [line.strip() for line in path.read_text().splitlines() if line.strip()]


def parse_xml(path: Path) -> ET.Element:
    try:
        return ET.parse(path).getroot()
    except ET.ParseError as err:
        line, col = err.position
        raise InputError(path, f"line {line} column {col}", f"malformed XML ({err})",
                         "the file may be truncated; restore it from the JAAD repository") from None


def read_video(path: str | Path, *, strict: bool = True) -> tuple[list[Track], dict]:
    """Behaviour tracks of one annotation file, and counts of what was skipped."""
    path = Path(path)
    root = parse_xml(path)
    video = root.findtext("meta/task/name") or path.stem
    width = float(root.findtext("meta/task/original_size/width") or 1920)
    skipped = {"unknown_action": 0, "bad_box": 0}
    tracks = []
    for t_index, node in enumerate(root.iter("track")):
        if node.get("label") != "pedestrian":
            continue
        rows = []
        for box in node.iter("box"):
            attrs = {a.get("name"): (a.text or "") for a in box}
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


def vehicle_path(root: str | Path, video: str) -> Path:
    return Path(root) / "annotations_vehicle" / f"{video}_vehicle.xml"


def read_vehicle(root: str | Path, video: str, *, strict: bool = True) -> np.ndarray | None:
    """Ego-vehicle state per frame as ``EGO`` codes (-1 unknown), or None where the file is absent."""
    path = vehicle_path(root, video)
    if not path.is_file():
        return None
    rows = []
    for i, f in enumerate(parse_xml(path).iter("frame")):
        try:
            frame = int(f.get("id"))
        except (TypeError, ValueError):
            raise InputError(path, f"frame entry {i}", f"frame id {f.get('id')!r} is not an integer") from None
        code = EGO.get(f.get("action"), -1)
        if code < 0 and strict:
            raise InputError(path, f"frame {frame}", f"unknown vehicle action {f.get('action')!r}",
                             f"expected one of {list(EGO)}, or set data.strict=false to treat it as unknown")
        rows.append((frame, code))
    if not rows:
        return np.zeros(0, np.int8)
    rows = np.array(rows, np.int64)
    if rows[:, 0].min() < 0:
        raise InputError(path, "vehicle_info", "negative frame id")
    codes = np.full(rows[:, 0].max() + 1, -1, np.int8)
    codes[rows[:, 0]] = rows[:, 1]
    return codes


def attach_ego(tracks: list[Track], codes: np.ndarray | None) -> None:
    """Set each track's ``ego`` from the video's per-frame codes (frames beyond them: -1)."""
    if codes is None:
        return
    padded = np.append(codes, np.int8(-1))  # index -1 for frames past the end
    for t in tracks:
        t.ego = padded[np.where(t.frames < len(codes), t.frames, len(codes))]


def read_videos(root: str | Path, videos: list[str], *, strict: bool = True,
                cache_dir: str | Path | None = None, progress: bool = True) -> tuple[list[Track], dict]:
    """Tracks (with ``ego``) of many videos and the summed skip counts; cached when cache_dir is set.

    Videos must exist (``annotations/<video>.xml``). A progress line goes to stderr while parsing.
    """
    root = Path(root)
    files = [root / "annotations" / f"{v}.xml" for v in videos]
    paths = files + [vehicle_path(root, v) for v in videos]
    cache = ArrayCache(cache_dir) if cache_dir is not None else None
    key = file_key(paths, PARSER_TAG, strict=strict)
    if cache is not None and (hit := cache.load(key)) is not None:
        skipped = dict(zip(hit.pop("skip_names").tolist(), hit.pop("skip_counts").tolist()))
        return unpack(hit), skipped
    tracks, skipped, started = [], {}, time.perf_counter()
    for i, (video, path) in enumerate(zip(videos, files)):
        found, skips = read_video(path, strict=strict)
        attach_ego(found, read_vehicle(root, video, strict=strict))
        tracks += found
        for k, n in skips.items():
            skipped[k] = skipped.get(k, 0) + n
        if progress:
            show_progress(i + 1, len(files), started)
    if cache is not None:
        cache.save(key, pack(tracks, skip_names=np.array(list(skipped), dtype=str),
                             skip_counts=np.array(list(skipped.values()), np.int64)))
    return tracks, skipped
