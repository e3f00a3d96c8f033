"""AlphaPose results JSON -> detections per frame.

The file is a list of ``{image_id, category_id, keypoints [x, y, score] * 17, score,
box [x, y, w, h], idx}``. ``score`` is AlphaPose's own combination of box and keypoint
scores (often 2.5-3.1), not a probability, so it is kept but never used as a confidence.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pedstate.tracks.errors import InputError
from pedstate.tracks.keypoints import NUM_JOINTS


@dataclass
class Detection:
    frame: int
    box: np.ndarray  # (4,) xtl, ytl, xbr, ybr
    keypoints: np.ndarray  # (17, 3) x, y, confidence
    score: float = 1.0
    track_id: int | None = None


def frame_number(image_id, path, entry: str) -> int:
    """Frame number from an image id: 12, "12.jpg", "frame_000012.png"."""
    if isinstance(image_id, int):
        return image_id
    digits = re.findall(r"\d+", Path(str(image_id)).stem)
    if not digits:
        raise InputError(path, entry, f"image_id {image_id!r} holds no frame number")
    return int(digits[-1])


def sanitize_keypoints(kp: np.ndarray, path, entry: str) -> np.ndarray:
    """(17, 3) float32 with finite coordinates; non-finite joints become missing (conf 0)."""
    kp = np.asarray(kp, dtype=np.float32)
    if kp.shape != (NUM_JOINTS, 3):
        raise InputError(path, entry, f"expected {NUM_JOINTS * 3} keypoint values, got {kp.size}",
                         "keypoints must be COCO-17 [x, y, score] triples")
    conf = kp[:, 2]
    if np.any(conf < 0) or np.any(np.isnan(conf)):
        raise InputError(path, entry, "negative or NaN keypoint confidence",
                         "confidences must lie in [0, 1]")
    bad = ~np.isfinite(kp[:, :2]).all(axis=1)
    kp = kp.copy()
    kp[bad] = 0.0
    kp[:, 2] = np.clip(kp[:, 2], 0.0, 1.0)
    return kp


def box_of(values, path, entry: str) -> np.ndarray:
    x, y, w, h = (float(v) for v in values)
    if not np.isfinite([x, y, w, h]).all() or w <= 0 or h <= 0:
        raise InputError(path, entry, f"zero-size or non-finite box {[x, y, w, h]}")
    return np.array([x, y, x + w, y + h], np.float32)


def read_alphapose(path: str | Path) -> list[Detection]:
    path = Path(path)
    try:
        items = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise InputError(path, f"line {err.lineno} column {err.colno}", f"malformed JSON ({err.msg})",
                         "the file may be truncated; re-run the pose estimator") from None
    if not isinstance(items, list):
        raise InputError(path, "top level", "expected a list of detections (AlphaPose results format)")
    detections = []
    for i, item in enumerate(items):
        entry = f"detection {i}"
        try:
            frame = frame_number(item["image_id"], path, entry)
            kp = sanitize_keypoints(np.asarray(item["keypoints"], np.float32).reshape(-1, 3)
                                    if len(item["keypoints"]) % 3 == 0 else item["keypoints"], path, entry)
            if "box" in item:
                box = box_of(item["box"], path, entry)
            else:
                box = keypoint_box(kp, path, entry)
        except (KeyError, TypeError) as err:
            raise InputError(path, entry, f"missing or malformed field {err}",
                             "each detection needs image_id and keypoints") from None
        idx = item.get("idx")
        if isinstance(idx, list):  # AlphaPose writes idx as [id] in some versions
            idx = idx[0] if idx else None
        detections.append(Detection(frame, box, kp, float(item.get("score", 1.0)),
                                    None if idx is None else int(idx)))
    return detections


def keypoint_box(kp: np.ndarray, path, entry: str, min_conf: float = 0.05) -> np.ndarray:
    """Box spanned by the confident joints, for sources that give no box."""
    ok = kp[:, 2] > min_conf
    if ok.sum() < 2:
        raise InputError(path, entry, "no box and fewer than two confident joints")
    xy = kp[ok, :2]
    lo, hi = xy.min(0), xy.max(0)
    pad = 0.1 * max(hi[1] - lo[1], 1.0)
    return np.array([lo[0] - pad, lo[1] - pad, hi[0] + pad, hi[1] + pad], np.float32)
