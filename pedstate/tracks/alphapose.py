"""AlphaPose results JSON -> detections per frame.

The file is a list of ``{image_id, category_id, keypoints [x, y, score] * 17, score,
box [x, y, w, h], idx}``. ``score`` is AlphaPose's own combination of box and keypoint
scores (often 2.5-3.1), not a probability, so it is kept but never used as a confidence.
"""

from __future__ import annotations

from pathlib import Path

from pedstate.tracks.detections import Detection, load_json, parse_detections


def read_alphapose(path: str | Path, skips: dict | None = None) -> list[Detection]:
    path = Path(path)
    return parse_detections(load_json(path), path, skips)
