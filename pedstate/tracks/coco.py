"""COCO-format keypoint results -> detections per frame.

Either the results list ``[{image_id (int), category_id, keypoints [x, y, v] * 17, score,
bbox [x, y, w, h]}]`` (like AlphaPose without ``idx``), or a dataset-style dict with
``images`` (id, file_name) and ``annotations``; there the frame number comes from the
image's file name. COCO has no track ids: tracks come from box overlap with annotations
(``pedstate.tracks.matching``) or from ``pedstate.tracks.linking.link_detections``.
"""

from __future__ import annotations

from pathlib import Path

from pedstate.errors import InputError
from pedstate.tracks.detections import Detection, frame_number, load_json, parse_detections


def read_coco(path: str | Path, skips: dict | None = None) -> list[Detection]:
    path = Path(path)
    data = load_json(path)
    frames = None
    if isinstance(data, dict):
        if "annotations" not in data:
            raise InputError(path, "top level", "a dict without 'annotations'",
                             "give COCO keypoint results (a list) or a COCO dataset dict with images and annotations")
        frames = {im["id"]: frame_number(im.get("file_name", im["id"]), path, f"image {im['id']}")
                  for im in data.get("images", []) if isinstance(im, dict) and "id" in im}
        data = data["annotations"]
    detections = parse_detections(data, path, skips, frames)
    for d in detections:
        d.track_id = None  # COCO ids are detection ids, not track ids
    return detections
