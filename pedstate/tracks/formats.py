"""Which pose-estimator output a run reads, and where each video's poses live.

Layout under ``data.poses`` (one entry per video, named like the annotation file):
  alphapose  <poses>/<video>.json                 AlphaPose results JSON
  coco       <poses>/<video>.json                 COCO keypoint results
  openpose   <poses>/<video>/*_keypoints.json     OpenPose --write_json, one file per frame
"""

from __future__ import annotations

from pathlib import Path

from pedstate.errors import InputError
from pedstate.tracks.alphapose import read_alphapose
from pedstate.tracks.coco import read_coco
from pedstate.tracks.detections import Detection
from pedstate.tracks.openpose import read_openpose

READERS = {"alphapose": read_alphapose, "coco": read_coco, "openpose": read_openpose}
PER_FRAME = {"openpose"}  # formats stored as a directory of files per video


def check_format(fmt: str) -> str:
    if fmt not in READERS:
        raise InputError("config", "data", f"data.pose_format must be one of {sorted(READERS)}, got {fmt!r}",
                         "e.g. data.pose_format=alphapose")
    return fmt


def pose_entry(poses: Path, video: str, fmt: str) -> Path:
    """Where ``video``'s poses are (file or directory); it may not exist."""
    return poses / video if fmt in PER_FRAME else poses / f"{video}.json"


def pose_videos(poses: Path, fmt: str) -> set[str]:
    """Videos that have poses in the directory."""
    if not poses.is_dir():
        raise InputError(poses, "data.poses", "pose directory not found",
                         f"data.poses must be a directory of per-video {fmt} output (see docs/data.md)")
    if fmt in PER_FRAME:
        return {p.name for p in poses.iterdir() if p.is_dir()}
    return {p.stem for p in poses.glob("*.json")}


def read_poses(poses: Path, video: str, fmt: str, skips: dict | None = None) -> list[Detection] | None:
    """Detections of one video, or None where the video has no pose entry."""
    entry = pose_entry(poses, video, fmt)
    if not entry.exists():
        return None
    return READERS[fmt](entry, skips)
