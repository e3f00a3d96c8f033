"""Where tracks come from: a JAAD-shaped annotation tree plus pose-estimator output.

The embedded default (``SyntheticSource``) writes a generated dataset in exactly those
formats and then reads it through ``JaadSource``, so a default run exercises the same
loaders as a real one.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from pedstate.tracks.alphapose import read_alphapose
from pedstate.tracks.errors import InputError
from pedstate.tracks.jaad import read_split, read_video
from pedstate.tracks.matching import attach_poses
from pedstate.tracks.track import OCCLUSION, UNKNOWN, Track

log = logging.getLogger(__name__)


class JaadSource:
    """Tracks of a JAAD-shaped tree, per subset.

    Args:
        root: the tree holding annotations/ and split_ids/.
        split: split_ids/<split>/ to use.
        subsets: subset name -> the split files it is made of, e.g. {"train": ["train"]}.
        poses: directory of AlphaPose results, one ``<video>.json`` per video; None = no poses
            (every frame a missing pose; only the ``box`` group carries information).
        max_occlusion: frames more occluded than this are neither trained nor scored.
        min_height: frames with a box lower than this (pixels) are neither trained nor scored.
        min_iou: box overlap needed to attach a pose to a track.
        strict: raise on bad entries; False counts and logs skips instead.
    """

    def __init__(self, root: str, split: str = "default", subsets: dict | None = None,
                 poses: str | None = None, max_occlusion: str = "part", min_height: float = 0.0,
                 min_iou: float = 0.3, strict: bool = True):
        self.root = Path(root)
        self.split = split
        self.subsets = {k: list(v) for k, v in (subsets or {"train": ["train"], "val": ["val"], "test": ["test"]}).items()}
        self.poses = Path(poses) if poses else None
        if max_occlusion not in OCCLUSION:
            raise ValueError(f"data.source.max_occlusion must be one of {list(OCCLUSION)}, got {max_occlusion!r}")
        self.max_occlusion = OCCLUSION[max_occlusion]
        self.min_height, self.min_iou, self.strict = min_height, min_iou, strict

    def load(self) -> dict[str, list[Track]]:
        if not (self.root / "annotations").is_dir():
            raise InputError(self.root, "annotations/", "no annotation directory",
                             "data.source.root must point at a JAAD checkout (holding annotations/ and split_ids/)")
        out = {}
        for name, files in self.subsets.items():
            videos = [v for f in files for v in read_split(self.root, self.split, f)]
            out[name] = [t for v in videos for t in self.read(v)]
            frames = sum(int((t.labels != UNKNOWN).sum()) for t in out[name])
            log.info("%s: %d videos, %d tracks, %d labelled frames", name, len(videos), len(out[name]), frames)
        return out

    def read(self, video: str) -> list[Track]:
        path = self.root / "annotations" / f"{video}.xml"
        if not path.is_file():
            raise InputError(self.root / "split_ids" / self.split, video,
                             f"split names video {video!r} but {path} does not exist")
        tracks, skipped = read_video(path, strict=self.strict)
        if any(skipped.values()):
            log.warning("%s: skipped %s", path, skipped)
        if self.poses is not None:
            pose_file = self.poses / f"{video}.json"
            if pose_file.is_file():
                stats = attach_poses(tracks, read_alphapose(pose_file), self.min_iou)
                log.debug("%s: %s", pose_file, stats)
            else:
                log.warning("%s: no pose file; all frames of %s carry a missing pose", pose_file, video)
        for t in tracks:
            h = t.boxes[:, 3] - t.boxes[:, 1]
            t.labels[(t.occlusion > self.max_occlusion) | (h < self.min_height)] = UNKNOWN
        return tracks


class SyntheticSource:
    """The embedded default: generated pedestrians written as a JAAD tree + AlphaPose JSON."""

    def __init__(self, cache_dir: str, num_videos: int = 60, seed: int = 0, **jaad_kwargs):
        self.cache_dir, self.num_videos, self.seed = Path(cache_dir), num_videos, seed
        self.jaad_kwargs = jaad_kwargs

    def load(self) -> dict[str, list[Track]]:
        from pedstate.synthetic import generate

        root = generate(self.cache_dir / "synthetic", num_videos=self.num_videos, seed=self.seed)
        log.info("synthetic dataset: %s", root)
        return JaadSource(str(root), poses=str(root / "poses" / "alphapose"), **self.jaad_kwargs).load()


def label_counts(tracks: list[Track]) -> np.ndarray:
    """Labelled frames per class: [standing, walking]."""
    labels = np.concatenate([t.labels for t in tracks]) if tracks else np.zeros(0, np.int8)
    return np.array([(labels == 0).sum(), (labels == 1).sum()])
