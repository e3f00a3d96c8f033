"""Detections per frame, and what every pose reader shares: frame numbers from image ids, track
ids, keypoints and boxes checked entry by entry, and the AlphaPose / COCO results list parsed.

Readers take ``skips``: None raises ``InputError`` on a bad detection; a dict counts the
skipped detections by reason instead (``data.strict=false``).
"""

from __future__ import annotations

import json
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pedstate.errors import InputError
from pedstate.tracks.keypoints import NUM_JOINTS
from pedstate.tracks.track import guard_keypoints

DIGITS = re.compile(r"\d+")
SIGNED = re.compile(r"\s*[+-]?\d+\s*")  # a file name that is a number: its sign counts ("-4" is no frame)


@dataclass
class Detection:
    frame: int
    box: np.ndarray  # (4,) xtl, ytl, xbr, ybr
    keypoints: np.ndarray  # (17, 3) x, y, confidence
    score: float = 1.0
    track_id: int | None = None


def load_json(path: Path):
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise InputError(path, f"line {err.lineno} column {err.colno}", f"malformed JSON ({err.msg})",
                         "the file may be truncated; re-run the pose estimator") from None
    except UnicodeDecodeError as err:
        raise InputError(path, f"byte {err.start}", "not a UTF-8 text file", "point data.poses at JSON files") from None


MAX_FRAME = 2**31 - 1  # frame numbers are stored as int64 and offset; anything past this is no frame


def frame_number(image_id, path, entry: str) -> int:
    """Frame number from an image id: 12, 12.0, "12.jpg", "frame_000012.png", "cam1/000012.jpg".

    The rule: an integer (or a whole float) is the frame; a string's file name without its
    extension is the frame where it is a number, else the one group of digits in it. A name with
    several numbers ("000012_cam1.jpg") is an error: which of them counts the frames is not known.

    >>> frame_number("frame_000012.png", "f.json", "detection 0")
    12
    >>> frame_number(1e30, "f.json", "detection 0")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pedstate.errors.InputError: f.json: detection 0: image_id 1e+30 is not a frame number in 0..2147483647 ...
    >>> frame_number("000012_cam1.jpg", "f.json", "detection 0")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pedstate.errors.InputError: f.json: detection 0: image_id '000012_cam1.jpg' holds several numbers (000012, 1): ...
    """
    if isinstance(image_id, bool) or image_id is None:
        frame = None
    elif isinstance(image_id, int):
        frame = image_id
    elif isinstance(image_id, float):  # 12.0 is frame 12; 1e30, 1.5, inf, nan are no frame
        whole = math.isfinite(image_id) and image_id.is_integer() and abs(image_id) <= MAX_FRAME
        frame = int(image_id) if whole else None
    else:
        stem = os.path.splitext(os.path.basename(str(image_id)))[0]
        digits = DIGITS.findall(stem)
        if not digits:
            raise InputError(path, entry, f"image_id {image_id!r} holds no frame number")
        if len(digits) > 1:
            raise InputError(path, entry, f"image_id {image_id!r} holds several numbers ({', '.join(digits)}): "
                             "which one is the frame is ambiguous", "name each frame's image by one number "
                             "(000012.jpg, frame_000012.png), or give image_id as the frame number")
        frame = int(stem) if SIGNED.fullmatch(stem) else int(digits[0])
    if frame is None or not 0 <= frame <= MAX_FRAME:
        raise InputError(path, entry, f"image_id {image_id!r} is not a frame number in 0..{MAX_FRAME}",
                         "image_id must be the frame number or the frame's file name")
    return frame


def track_index(idx, path, entry: str) -> int | None:
    """AlphaPose's tracker id: an integer (or [integer]); absent = none. A string, boolean,
    fraction or non-finite number is an error naming the entry (not a silent relink).

    >>> track_index([3], "f.json", "detection 0"), track_index(-1, "f.json", "detection 0")
    (3, -1)
    """
    if isinstance(idx, list):  # AlphaPose writes idx as [id] in some versions
        idx = idx[0] if idx else None
    if idx is None:
        return None
    if isinstance(idx, float) and math.isfinite(idx) and idx.is_integer():
        idx = int(idx)
    if isinstance(idx, bool) or not isinstance(idx, int) or abs(idx) > MAX_FRAME:
        raise InputError(path, entry, f"idx {idx!r} is not an integer track id",
                         "idx must be AlphaPose's integer track id, or absent for untracked detections")
    return idx


def numbers_only(values) -> bool:
    """True where every value is a JSON number or null (a missing coordinate: NaN, so a missing
    joint), flat or as [x, y, c] triples: no strings or booleans, which NumPy would otherwise
    turn into numbers without a word.

    >>> numbers_only([1, 2.5, None]), numbers_only([[1, 2, 0.9]]), numbers_only([1, "2"]), numbers_only([True])
    (True, True, False, False)
    """
    if not isinstance(values, (list, tuple)):
        return False
    return all(type(v) in NUMBER or (isinstance(v, (list, tuple)) and all(type(u) in NUMBER for u in v))
               for v in values)


NUMBER = (float, int, type(None))


def sanitize_keypoints(kp, path, entry: str, num_joints: int = NUM_JOINTS) -> np.ndarray:
    """(J, 3) float32 keypoints of one entry: the wrong count or a negative/NaN confidence is an
    error naming the entry; the rest is repaired by ``guard_keypoints`` (non-finite joints missing)."""
    try:
        if not (numbers_only(kp) or (isinstance(kp, np.ndarray) and kp.dtype.kind in "iuf")):
            raise TypeError
        kp = np.asarray(kp, dtype=np.float32)
    except (TypeError, ValueError):
        raise InputError(path, entry, "keypoints are not a list of numbers") from None
    if kp.size != num_joints * 3:
        raise InputError(path, entry, f"expected {num_joints * 3} keypoint values, got {kp.size}",
                         f"keypoints must be {num_joints} [x, y, score] triples")
    kp = kp.reshape(num_joints, 3).copy()
    conf = kp[:, 2]
    if np.any(conf < 0) or np.any(np.isnan(conf)):
        raise InputError(path, entry, "negative or NaN keypoint confidence", "confidences must lie in [0, 1]")
    return guard_keypoints(kp)


def stacked_keypoints(items: list) -> np.ndarray | None:
    """(N, J, 3) keypoints of every entry in one conversion, guarded, or None where any entry is
    irregular: the per-entry path (``sanitize_keypoints``) then finds it and names it."""
    try:
        if not all(numbers_only(item["keypoints"]) for item in items):
            return None
        kp = np.array([item["keypoints"] for item in items], dtype=np.float32)
    except (TypeError, ValueError, KeyError, IndexError):
        return None
    if kp.shape != (len(items), NUM_JOINTS * 3):
        return None
    kp = kp.reshape(len(items), NUM_JOINTS, 3)
    conf = kp[..., 2]
    if np.isnan(conf).any() or (conf < 0).any():
        return None
    return guard_keypoints(kp)


def stacked_boxes(items: list) -> np.ndarray | None:
    """(N, 4) xyxy boxes of every entry in one conversion, or None where any entry lacks a
    regular box (the per-entry path then handles it)."""
    try:
        b = np.array([item.get("box", item.get("bbox")) for item in items], dtype=np.float64)
    except (TypeError, ValueError, AttributeError):
        return None
    if b.shape != (len(items), 4) or not np.isfinite(b).all() or (b[:, 2:] <= 0).any():
        return None
    b[:, 2:] += b[:, :2]
    return b.astype(np.float32)


def box_of(values, path, entry: str) -> np.ndarray:
    try:
        x, y, w, h = (float(v) for v in values)
    except (TypeError, ValueError):
        raise InputError(path, entry, f"box {values!r} is not four numbers [x, y, w, h]") from None
    if not np.isfinite([x, y, w, h]).all() or w <= 0 or h <= 0:
        raise InputError(path, entry, f"zero-size or non-finite box {[x, y, w, h]}")
    return np.array([x, y, x + w, y + h], np.float32)


def keypoint_box(kp: np.ndarray, path, entry: str, min_conf: float = 0.05) -> np.ndarray:
    """Box spanned by the confident joints, padded by 10% of its height, for sources with no box."""
    ok = kp[:, 2] > min_conf
    if ok.sum() < 2:
        raise InputError(path, entry, "no box and fewer than two confident joints")
    xy = kp[ok, :2]
    lo, hi = xy.min(0), xy.max(0)
    pad = 0.1 * max(hi[1] - lo[1], 1.0)
    return np.array([lo[0] - pad, lo[1] - pad, hi[0] + pad, hi[1] + pad], np.float32)


def skip_or_raise(err: InputError, skips: dict | None, reason: str) -> None:
    if skips is None:
        raise err
    skips[reason] = skips.get(reason, 0) + 1


def parse_detections(items, path: Path, skips: dict | None, frames=None) -> list[Detection]:
    """AlphaPose / COCO-results entries -> detections; ``frames`` maps image_id -> frame if given."""
    if not isinstance(items, list):
        raise InputError(path, "top level", "expected a list of detections (AlphaPose / COCO results format)")
    detections, entries = [], []
    stacked, boxes = stacked_keypoints(items), stacked_boxes(items)
    frame_of = {} if frames is None else frames  # an image id repeats for every person in its frame
    for i, item in enumerate(items):
        entry = f"detection {i}"
        try:
            if not isinstance(item, dict) or "image_id" not in item or "keypoints" not in item:
                raise InputError(path, entry, "missing field image_id or keypoints",
                                 "each detection needs image_id and keypoints")
            image_id = item["image_id"]
            try:
                frame = frame_of[image_id]
            except (KeyError, TypeError):
                frame = frame_number(image_id, path, entry)
                if frames is None and isinstance(image_id, (int, str)):
                    frame_of[image_id] = frame
            kp = stacked[i] if stacked is not None else sanitize_keypoints(item["keypoints"], path, entry)
            if boxes is not None:
                box = boxes[i]
            else:
                box = item.get("box", item.get("bbox"))
                box = keypoint_box(kp, path, entry) if box is None else box_of(box, path, entry)
            idx = track_index(item.get("idx"), path, entry)
        except InputError as err:
            skip_or_raise(err, skips, "bad_detection")
            continue
        score = item.get("score", 1.0)
        score = float(score) if isinstance(score, (int, float)) and math.isfinite(score) else 1.0
        detections.append(Detection(frame, box, kp, score, idx))
        entries.append(entry)
    return untracked_as_none(detections, entries, path, skips)


def untracked_as_none(detections: list[Detection], entries: list[str], path, skips) -> list[Detection]:
    """A negative idx everywhere means "no tracker ran": no ids (tracks are then linked by box
    overlap). A negative idx among real ones is an error naming the entry (or a counted skip)."""
    negative = [d.track_id is not None and d.track_id < 0 for d in detections]
    if not any(negative):
        return detections
    if all(negative):
        for d in detections:
            d.track_id = None
        return detections
    first = negative.index(True)
    skip_or_raise(InputError(path, entries[first], f"idx {detections[first].track_id} among non-negative track ids",
                             "give every detection its tracker's id (>= 0), or drop idx from all of them"),
                  skips, "bad_detection")
    skips["bad_detection"] += sum(negative) - 1  # strict=false: every one skipped, the first counted above
    return [d for d, neg in zip(detections, negative) if not neg]
