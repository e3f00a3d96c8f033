"""AlphaPose results JSON -> detections per frame (and the helpers every pose reader shares).

The file is a list of ``{image_id, category_id, keypoints [x, y, score] * 17, score,
box [x, y, w, h], idx}``. ``score`` is AlphaPose's own combination of box and keypoint
scores (often 2.5-3.1), not a probability, so it is kept but never used as a confidence.

Readers take ``skips``: None raises ``InputError`` on a bad detection; a dict counts the
skipped detections by reason instead (``data.strict=false``).
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pedstate.tracks.errors import InputError
from pedstate.tracks.keypoints import NUM_JOINTS
from pedstate.tracks.track import guard_keypoints


DIGITS = re.compile(r"\d+")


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


def frame_number(image_id, path, entry: str) -> int:
    """Frame number from an image id: 12, "12.jpg", "frame_000012.png"."""
    if isinstance(image_id, int) and not isinstance(image_id, bool):
        return image_id
    digits = DIGITS.findall(os.path.splitext(os.path.basename(str(image_id)))[0])  # the file stem
    if not digits:
        raise InputError(path, entry, f"image_id {image_id!r} holds no frame number")
    return int(digits[-1])


def sanitize_keypoints(kp, path, entry: str, num_joints: int = NUM_JOINTS) -> np.ndarray:
    """(J, 3) float32 keypoints of one entry: the wrong count or a negative/NaN confidence is an
    error naming the entry; the rest is repaired by ``guard_keypoints`` (non-finite joints missing)."""
    try:
        if not isinstance(kp, (list, tuple, np.ndarray)):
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
    detections = []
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
        except InputError as err:
            skip_or_raise(err, skips, "bad_detection")
            continue
        idx = item.get("idx")
        if isinstance(idx, list):  # AlphaPose writes idx as [id] in some versions
            idx = idx[0] if idx else None
        score = item.get("score", 1.0)
        detections.append(Detection(frame, box, kp, float(score) if isinstance(score, (int, float)) else 1.0,
                                    int(idx) if isinstance(idx, (int, float)) else None))
    return detections


def read_alphapose(path: str | Path, skips: dict | None = None) -> list[Detection]:
    path = Path(path)
    return parse_detections(load_json(path), path, skips)
