"""Where tracks come from: a JAAD-shaped annotation tree plus pose-estimator output.

The embedded default (``SyntheticSource``) writes a generated dataset in exactly those
formats and then reads it through ``JaadSource``, so a default run exercises the same
loaders as a real one.
"""

from __future__ import annotations

import logging
import time
from collections import Counter
from pathlib import Path

import numpy as np

from pedstate.cache import file_key
from pedstate.errors import InputError
from pedstate.features.groups import POSE_GROUPS
from pedstate.progress import show_progress
from pedstate.tracks.formats import check_format, pose_entry, pose_videos, read_poses
from pedstate.tracks.jaad import read_split, read_videos
from pedstate.tracks.matching import attach_poses
from pedstate.tracks.track import OCCLUSION, PARSER_TAG, UNKNOWN, Track

log = logging.getLogger(__name__)


BOX_SOURCES = ("annotation", "detector")  # JaadSource(box_source=...)


class JaadSource:
    """Tracks of a JAAD-shaped tree, per subset.

    Args:
        root: the tree holding annotations/, annotations_vehicle/ and split_ids/.
        split: split_ids/<split>/ to use (default, all_videos, high_visibility).
        subsets: subset name -> the split files it is made of, e.g. {"train": ["train", "val"]}.
        holdout_every: if set, every N-th video of the train subset (sorted by name, the N-th,
            2N-th, ...) is moved to a "val" subset: the validation hold-out of the paper protocol.
        holdout_fold: which of the N interleaved groups is held out (0..N-1; None = N-1, the
            N-th, 2N-th, ...): sweeping it over 0..N-1 is N-fold cross-validation by video.
        poses: directory of pose-estimator output, one entry per video (see pose_format);
            None = no poses (every frame a missing pose; only the ``box`` group carries information).
        pose_format: alphapose (<video>.json), coco (<video>.json) or openpose (<video>/*_keypoints.json).
        max_occlusion: frames more occluded than this (none < part < full) are neither trained nor scored.
        min_height: frames with a box lower than this (pixels) are neither trained nor scored.
        require_pose: frames without a matched pose are neither trained nor scored (e.g. to score
            only the frames a pose sample covers); by default they count, with a missing pose.
        train_fraction: keep this share of the train subset's videos (after any hold-out), the
            same ones for a given share and each share's within every larger one: a learning curve.
        min_iou: box overlap needed to attach a pose to a track.
        box_source: the boxes the tracks carry where a pose is attached: ``annotation`` (the
            annotator's) or ``detector`` (the pose entry's own box, as ``predict`` reads pose files:
            a box group trained on it sees the boxes it will be run on).
        strict: raise on bad entries; False counts and logs skips instead.
        cache_dir: where parsed annotations are cached (None: no cache).
    """

    def __init__(self, root: str, split: str = "default", subsets: dict | None = None,
                 holdout_every: int | None = None, holdout_fold: int | None = None, poses: str | None = None, pose_format: str = "alphapose",
                 max_occlusion: str = "part", min_height: float = 0.0, min_iou: float = 0.3,
                 strict: bool = True, cache_dir: str | None = None, require_pose: bool = False,
                 train_fraction: float = 1.0, box_source: str = "annotation"):
        self.root = Path(root)
        self.split = split
        self.subsets = {k: list(v) for k, v in (subsets or {"train": ["train"], "val": ["val"], "test": ["test"]}).items()}
        if holdout_every is not None and (holdout_every < 2 or "train" not in self.subsets or "val" in self.subsets):
            raise InputError("config", "data",
                             "data.holdout_every needs an integer >= 2, a train subset and no val subset "
                             f"(got holdout_every={holdout_every}, subsets={list(self.subsets)})", "e.g. sweep=cv")
        if holdout_fold is not None and not (holdout_every and 0 <= holdout_fold < holdout_every):
            raise InputError("config", "data",
                             f"data.holdout_fold must be in 0..data.holdout_every-1 (got holdout_fold="
                             f"{holdout_fold}, holdout_every={holdout_every})", "e.g. data.holdout_fold=0")
        if not 0.0 < train_fraction <= 1.0 or (train_fraction < 1.0 and "train" not in self.subsets):
            raise InputError("config", "data", f"data.train_fraction must be in (0, 1] and needs a train subset (got "
                             f"{train_fraction}, subsets={list(self.subsets)})", "e.g. data.train_fraction=0.5")
        self.train_fraction = train_fraction
        self.holdout_every = holdout_every
        self.holdout_fold = holdout_every - 1 if holdout_every and holdout_fold is None else holdout_fold
        self.poses = Path(poses) if poses else None
        self.pose_format = check_format(pose_format)
        if max_occlusion not in OCCLUSION:
            raise InputError("config", "data",
                             f"data.max_occlusion must be one of {list(OCCLUSION)}, got {max_occlusion!r}",
                             "e.g. data.max_occlusion=part")
        self.max_occlusion = OCCLUSION[max_occlusion]
        self.min_height, self.min_iou, self.strict, self.require_pose = min_height, min_iou, strict, require_pose
        self.cache_dir = Path(cache_dir) / "jaad" if cache_dir else None
        if box_source not in BOX_SOURCES:
            raise InputError("config", "data", f"data.box_source must be one of {list(BOX_SOURCES)}, "
                             f"got {box_source!r}", "e.g. data.box_source=detector")
        self.box_source = box_source

    def videos(self, train_share: bool = True) -> dict[str, list[str]]:
        """Subset -> video names, hold-out (and ``train_fraction`` unless train_share is False) applied;
        videos without an annotation file fail or are skipped."""
        out = {name: [v for f in files for v in read_split(self.root, self.split, f)] for name, files in self.subsets.items()}
        self.check_disjoint(out)
        if self.holdout_every:
            train = sorted(out["train"])
            n, k = self.holdout_every, self.holdout_fold
            out["val"] = train[k::n]
            out["train"] = [v for i, v in enumerate(train) if i % n != k]
        for name, vids in out.items():
            missing = [v for v in vids if not (self.root / "annotations" / f"{v}.xml").is_file()]
            if missing and self.strict:
                raise InputError(self.root / "split_ids" / self.split, f"{name}: {missing[0]}",
                                 f"{len(missing)} video(s) named by the split have no annotations/<video>.xml",
                                 "restore the annotation files, or set data.strict=false to skip those videos")
            if missing:
                log.warning("%s: skipping %d video(s) with no annotation file: %s", name, len(missing), missing[:5])
                out[name] = [v for v in vids if v not in set(missing)]
        return self.train_share(out) if train_share else out

    def check_disjoint(self, listed: dict[str, list[str]]) -> None:
        """A video listed twice in a subset, or in two subsets, is an error naming the split files:
        taken as is, it would count its frames twice or score on training videos."""
        files = lambda name: ", ".join(f"{self.split}/{f}.txt" for f in self.subsets[name])  # noqa: E731
        seen: dict[str, str] = {}
        for name, vids in listed.items():
            dup = next((v for v, n in Counter(vids).items() if n > 1), None)
            if dup is not None:
                raise InputError(self.root / "split_ids" / self.split, f"{name} ({files(name)}): {dup}",
                                 "video listed twice", "list each video once across the split files of a subset")
            for v in vids:
                if v in seen:
                    raise InputError(self.root / "split_ids" / self.split, f"{v}",
                                     f"listed in subset {seen[v]} ({files(seen[v])}) and in {name} ({files(name)})",
                                     "each video may belong to one subset: fix the split files or data.subsets")
                seen[v] = name

    def cache_key(self) -> dict:
        """What the loaded tracks derive from, for the feature cache (``pedstate.sequences.on_disk``):
        the settings and the path, size and modification time of every file read (annotations,
        vehicle files, split files, poses), so an edited annotation or pose file makes a new entry."""
        settings = {k: str(v) for k, v in sorted(vars(self).items()) if k not in ("cache_dir", "pose_stats")
                    and (k, v) != ("box_source", "annotation")}  # the default keeps the key it had
        return {"settings": settings, "files": file_key(self.input_files(), PARSER_TAG)}

    def input_files(self) -> list[Path]:
        files = sorted(self.root.glob("split_ids/*/*.txt"))
        files += sorted(self.root.glob("annotations/*.xml")) + sorted(self.root.glob("annotations_vehicle/*.xml"))
        if self.poses is not None and self.poses.is_dir():
            files += sorted(self.poses.rglob("*.json"))
        return files

    def train_share(self, subsets: dict[str, list[str]]) -> dict[str, list[str]]:
        """``subsets`` with ``train_fraction`` of its train videos: a fixed shuffle's prefix, nested across fractions."""
        if self.train_fraction == 1.0:
            return subsets
        train = sorted(subsets["train"])
        order = np.random.default_rng(0).permutation(len(train))
        keep = {train[i] for i in order[:max(1, round(self.train_fraction * len(train)))]}
        return subsets | {"train": [v for v in subsets["train"] if v in keep]}

    def load(self) -> dict[str, list[Track]]:
        if not (self.root / "annotations").is_dir():
            raise InputError(self.root, "annotations/", "no annotation directory",
                             "data.root must point at a JAAD checkout (holding annotations/ and split_ids/)")
        listed = self.videos(train_share=False)  # parsed whole: every train_fraction reuses one cache entry
        subsets = self.train_share(listed)
        parsed = sorted({v for vids in listed.values() for v in vids})
        tracks, skipped = read_videos(self.root, parsed, strict=self.strict, cache_dir=self.cache_dir)
        if any(skipped.values()):
            log.warning("annotations: skipped %s (data.strict=false)", skipped)
        by_video: dict[str, list[Track]] = {v: [] for v in sorted({v for vids in subsets.values() for v in vids})}
        tracks = [t for t in tracks if t.video in by_video]
        for t in tracks:
            by_video[t.video].append(t)
        if self.poses is not None:
            self.attach(by_video)
        for t in tracks:
            t.labels[(t.occlusion > self.max_occlusion) | (t.heights < self.min_height)] = UNKNOWN
            if self.require_pose:
                t.labels[~t.pose_mask] = UNKNOWN
        out = {}
        for name, vids in subsets.items():
            out[name] = [t for v in vids for t in by_video[v]]
            c = label_counts(out[name])
            log.info("%s: %d videos, %d tracks, %d walking / %d standing labelled frames",
                     name, len(vids), len(out[name]), c[1], c[0])
        return out

    def attach(self, by_video: dict[str, list[Track]]) -> None:
        """Attach poses to every video's tracks; log matched / missing frames and surplus pose videos."""
        available = pose_videos(self.poses, self.pose_format)
        extra = sorted(available - set(by_video))
        # Poses of a video that has no annotation file at all: a wrong data.poses or misnamed files.
        orphans = [v for v in extra if not (self.root / "annotations" / f"{v}.xml").is_file()]
        if orphans and self.strict:
            raise InputError(pose_entry(self.poses, orphans[0], self.pose_format), "data.poses",
                             f"{len(orphans)} pose video(s) have no annotations/<video>.xml under {self.root}",
                             "name each pose entry like its annotation file (video_0001.json), check data.poses, "
                             "or set data.strict=false to ignore them")
        if orphans:
            log.warning("%s: ignoring %d pose video(s) with no annotation file, e.g. %s (data.strict=false)",
                        self.poses, len(orphans), orphans[:3])
        if len(extra) > len(orphans):
            log.info("%s: %d pose video(s) are annotated but not in this run's subsets (ignored)",
                     self.poses, len(extra) - len(orphans))
        totals = {"frames": 0, "matched": 0, "missing": 0, "detections": 0, "unused_detections": 0}
        skips: dict | None = None if self.strict else {}
        no_pose, started = [], time.perf_counter()
        for i, (video, tracks) in enumerate(by_video.items()):
            detections = read_poses(self.poses, video, self.pose_format, skips) if video in available else None
            if detections is None:
                no_pose.append(video)
                detections = []
            for k, v in attach_poses(tracks, detections, self.min_iou, self.box_source == "detector").items():
                totals[k] += v
            show_progress(i + 1, len(by_video), started, f"[poses] matched {{}} {self.pose_format} videos")
        if no_pose:
            log.warning("%s: %d of %d videos have no %s poses; their frames carry a missing pose",
                        self.poses, len(no_pose), len(by_video), self.pose_format)
        if skips:
            log.warning("%s: skipped bad pose entries %s (data.strict=false)", self.poses, skips)
        log.info("poses (%s): %d of %d frames matched (%.1f%%), %d missing; %d of %d detections unused",
                 self.pose_format, totals["matched"], totals["frames"], 100 * totals["matched"] / max(totals["frames"], 1),
                 totals["missing"], totals["unused_detections"], totals["detections"])
        self.pose_stats = totals


class SyntheticSource:
    """The embedded default: generated pedestrians written as a JAAD tree + AlphaPose JSON."""

    def __init__(self, cache_dir: str, num_videos: int | None = None, seed: int = 0, library_fraction: float = 0.0,
                 motion_library: str | None = None, step_width: str | None = None, parked_fraction: float = 0.0,
                 noise_scale: float = 1.0, **jaad_kwargs):
        self.cache_dir, self.num_videos, self.seed = Path(cache_dir), num_videos, seed
        # the share of pedestrians moving as recorded people (conf/motion/), from which library
        self.library_fraction, self.motion_library = float(library_fraction or 0.0), motion_library
        self.step_width = step_width  # walkers' feet (synthetic.behaviour.STEP_WIDTHS); None: the generator's default
        self.parked_fraction = float(parked_fraction or 0.0)  # the share of videos filmed from a parked car
        # the pose estimator's localisation error, x the generator's own (resolve_params checks it)
        self.noise_scale = 1.0 if noise_scale is None else noise_scale
        self.jaad_kwargs = jaad_kwargs

    def _params(self) -> dict:
        """The generator's parameters set here, beside the number of videos and the seed."""
        motion = {"library_fraction": self.library_fraction, "motion_library": self.motion_library}
        return {**(motion if self.library_fraction > 0 else {}),
                **({"step_width": self.step_width} if self.step_width else {}),
                **({"parked_fraction": self.parked_fraction} if self.parked_fraction > 0 else {}),
                **({"noise_scale": self.noise_scale} if self.noise_scale != 1.0 else {})}

    def load(self) -> dict[str, list[Track]]:
        return self.source().load()

    def source(self) -> JaadSource:
        """The JAAD-shaped tree, generated first if the cache does not hold it yet."""
        from pedstate.synthetic import NUM_VIDEOS, generate

        n = NUM_VIDEOS if self.num_videos is None else self.num_videos
        root = generate(self.cache_dir / "synthetic", num_videos=n, seed=self.seed, **self._params())
        log.info("synthetic dataset: %s", root)
        return JaadSource(str(root), poses=str(root / "poses" / "alphapose"), cache_dir=str(self.cache_dir),
                          **self.jaad_kwargs)

    def cache_key(self) -> dict:
        """The generated files' identity, as for any JAAD tree (an edited file makes a new entry)."""
        return {"synthetic": [self.num_videos, self.seed, *self._params().values()], **self.source().cache_key()}


def check_poses_for(source, features) -> None:
    """Pose feature groups on a JAAD tree without ``data.poses`` would train and score on
    all-zero poses: an error naming the key (the box group alone needs no poses)."""
    pose_groups = [g for g in features.groups if g in POSE_GROUPS]
    if isinstance(source, JaadSource) and source.poses is None and pose_groups:
        raise InputError("config", "data.poses", f"not set, but features {pose_groups} are computed from poses",
                         "pass data.poses=<dir of pose-estimator output> (and data.pose_format=...), "
                         "or features=box for the box track alone")


def label_counts(tracks: list[Track]) -> np.ndarray:
    """Labelled frames per class: [standing, walking]."""
    labels = np.concatenate([t.labels for t in tracks]) if tracks else np.zeros(0, np.int8)
    return np.array([(labels == 0).sum(), (labels == 1).sum()])
