"""OpenPose per-frame JSON (``--write_json``) -> detections, mapped to COCO-17.

One file per frame, ``<name>_<frame>_keypoints.json`` holding ``{"people": [{"pose_keypoints_2d":
[x, y, c] * K}]}``; the frame number is the last number in the name before ``_keypoints``.
The layout follows from K: 25 = BODY_25, 18 = COCO-18. OpenPose writes (0, 0, 0) for an
undetected joint, which is a missing joint here too. A person with fewer than two detected
joints gives no box and is counted as skipped, never an error (OpenPose emits such people).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from pedstate.errors import InputError
from pedstate.tracks.detections import (
    Detection,
    frame_number,
    keypoint_box,
    load_json,
    numbers_only,
    sanitize_keypoints,
    skip_or_raise,
)

# COCO-17 joint i is OpenPose joint MAP[i]: nose, eyes, ears, shoulders, elbows, wrists, hips, knees, ankles.
BODY_25 = np.array([0, 16, 15, 18, 17, 5, 2, 6, 3, 7, 4, 12, 9, 13, 10, 14, 11])
COCO_18 = np.array([0, 15, 14, 17, 16, 5, 2, 6, 3, 7, 4, 11, 8, 12, 9, 13, 10])
LAYOUTS = {25: BODY_25, 18: COCO_18}
LAST_NUMBER = re.compile(r"\d+$")


def to_coco17(values, path, entry: str) -> np.ndarray:
    """Flat OpenPose keypoints (BODY_25 or COCO-18) -> (17, 3) COCO-17."""
    if not numbers_only(values):  # a string or boolean would otherwise pass as a number, or fail unnamed
        raise InputError(path, entry, "pose_keypoints_2d is not a flat list of numbers",
                         "re-run OpenPose with --write_json, or pass strict=false to skip such people")
    flat = np.asarray(values, dtype=np.float32).ravel()
    k = flat.size // 3
    if flat.size % 3 or k not in LAYOUTS:
        raise InputError(path, entry, f"{flat.size} keypoint values: neither BODY_25 (75) nor COCO-18 (54)",
                         "run OpenPose with --model_pose BODY_25 or COCO")
    kp = sanitize_keypoints(flat.reshape(k, 3), path, entry, num_joints=k)
    return kp[LAYOUTS[k]]


def frame_files(directory: Path) -> list[Path]:
    return sorted(directory.glob("*_keypoints.json")) or sorted(directory.glob("*.json"))


def read_openpose(directory: str | Path, skips: dict | None = None) -> list[Detection]:
    directory = Path(directory)
    if not directory.is_dir():
        raise InputError(directory, "pose directory", "not a directory",
                         "OpenPose poses are one directory per video of per-frame *_keypoints.json files")
    detections = []
    for path in frame_files(directory):
        name = path.name.removesuffix(".json").removesuffix("_keypoints")
        last = LAST_NUMBER.search(name)  # OpenPose numbers the frame last: video_0054_000000000193 -> 193
        frame = frame_number(int(last.group()) if last else name, path, "file name")
        data = load_json(path)
        people = data.get("people") if isinstance(data, dict) else None
        if not isinstance(people, list):
            raise InputError(path, "top level", "no 'people' list (not OpenPose --write_json output)")
        for i, person in enumerate(people):
            entry = f"person {i}"
            try:
                values = person.get("pose_keypoints_2d") if isinstance(person, dict) else None
                if not values:
                    raise InputError(path, entry, "no pose_keypoints_2d")
                kp = to_coco17(values, path, entry)
            except InputError as err:
                skip_or_raise(err, skips, "bad_person")
                continue
            if (kp[:, 2] > 0.05).sum() < 2:
                if skips is not None:
                    skips["too_few_joints"] = skips.get("too_few_joints", 0) + 1
                continue
            pid = person.get("person_id")
            pid = pid[0] if isinstance(pid, list) and pid else pid
            detections.append(Detection(frame, keypoint_box(kp, path, entry), kp, float(kp[:, 2].mean()),
                                        int(pid) if isinstance(pid, int) and pid >= 0 else None))
    return detections
