"""Per-frame walking/standing for pose-estimator output, streamed as it would be online
(``python -m pedstate.predict input=<poses> output=preds.csv [ckpt_path=...]``; without
``ckpt_path``, the shipped model: ``pedstate.pretrained``).

Writes one row per (clip, track, frame): ``clip,track,frame,p_walking,state``. A clip is an
AlphaPose file (its stem) or an OpenPose directory (its name); a track is the input's track id
(AlphaPose ``idx``, OpenPose ``person_id``), or where the input has none, tracks linked online
(``tracks.linking.link_detections``: one-to-one assignment on box overlap and keypoint
similarity). Predictions are causal: the streaming estimator runs through each clip frame by
frame, as it would online.
"""

from __future__ import annotations

import csv
import logging
import os
import time
from collections import defaultdict
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from omegaconf import DictConfig

from pedstate.atomic import replacing
from pedstate.errors import InputError
from pedstate.prediction.inputs import check_output, find_clips
from pedstate.prediction.settings import PredictSettings

log = logging.getLogger(__name__)
HEADER = ["clip", "track", "frame", "p_walking", "state"]


def clip_tracks(detections, clip: str, linking, path: Path | str = "", skips: dict | None = None):
    """Tracks from the input's ids where every detection has one, else linked with the settings
    ``linking.max_gap``, ``linking.min_similarity`` and ``linking.min_length`` (a config)."""
    from pedstate.tracks.linking import link_detections

    if detections and all(d.track_id is not None for d in detections):
        return tracks_by_id(detections, clip, path, skips), "input track ids"
    tracks = link_detections(detections, linking.min_similarity, linking.max_gap, video=clip,
                             min_length=linking.min_length)
    return tracks, "linked by box and keypoint assignment"


def tracks_by_id(detections, clip: str, path: Path | str = "", skips: dict | None = None) -> list:
    """One track per input track id. Two detections of one id in one frame are an error naming
    the file (``skips`` None: ``strict=true``); with ``skips`` the best-scoring one is kept and
    the others counted."""
    from pedstate.tracks.detections import skip_or_raise
    from pedstate.tracks.track import UNKNOWN, Track

    by_id = defaultdict(dict)
    for d in detections:
        best = by_id[d.track_id].get(d.frame)
        if best is not None:
            err = InputError(path, f"track idx {d.track_id} frame {d.frame}", "two detections of one track in one frame",
                             "give each frame one detection per idx, or pass strict=false to keep the best-scoring")
            skip_or_raise(err, skips, "duplicate_frame")
        if best is None or d.score > best.score:
            by_id[d.track_id][d.frame] = d
    tracks = []
    for tid, per_frame in sorted(by_id.items()):
        dets = [per_frame[f] for f in sorted(per_frame)]
        tracks.append(Track(clip, str(tid), [d.frame for d in dets], np.stack([d.keypoints for d in dets]),
                            np.stack([d.box for d in dets]), np.full(len(dets), UNKNOWN), np.ones(len(dets), bool)))
    return tracks


def stream_clip(estimator, tracks) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """p_walking and the state (walking, bool) for every frame of every track, by feeding the clip
    frame by frame to an estimator built with ``hysteresis`` (the states it keeps per track)."""
    estimator.reset()
    frames = np.concatenate([t.frames for t in tracks])
    owner = np.concatenate([np.full(len(t), i) for i, t in enumerate(tracks)])
    kp, boxes = np.concatenate([t.keypoints for t in tracks]), np.concatenate([t.boxes for t in tracks])
    order = np.argsort(frames, kind="stable")
    p, walking = np.empty(len(frames), np.float32), np.empty(len(frames), bool)
    cuts = np.flatnonzero(np.diff(frames[order])) + 1
    for rows in np.split(order, cuts):
        p[rows] = estimator.update_arrays(int(frames[rows[0]]), owner[rows], kp[rows], boxes[rows])
        walking[rows] = estimator.walking(owner[rows])
    ends = np.cumsum([len(t) for t in tracks])[:-1]
    return np.split(p, ends), np.split(walking, ends)


@dataclass
class ClipPrediction:
    """One clip predicted: its non-empty tracks, and per track p_walking and the state (walking,
    bool) of every frame; how the tracks were found and the entries skipped (None when strict)."""

    clip: str
    fmt: str
    path: Path
    tracks: list
    p_walking: list[np.ndarray]
    walking: list[np.ndarray]
    how: str
    skips: dict | None

    def rows(self) -> list[list]:
        """The output rows (HEADER's columns, ``p_walking`` with 6 decimals)."""
        return [[self.clip, t.track_id, int(fr), f"{q:.6f}", "walking" if w else "standing"]
                for t, p, walking in zip(self.tracks, self.p_walking, self.walking)
                for fr, q, w in zip(t.frames, p, walking)]

    def account(self) -> str:
        """The log's account of the clip: tracks, how they were found, frames, skipped entries."""
        frames = sum(len(t) for t in self.tracks)
        skipped = f"; skipped {self.skips}" if self.skips else ""
        return f"{len(self.tracks)} tracks ({self.how}), {frames} frames{skipped}"


def read_clip(clip: str, fmt: str, path: Path, settings, edit=None) -> tuple[list, str, dict | None]:
    """One clip's non-empty tracks as predict reads them, how they were found, and the entries
    skipped (``settings.strict`` false; None when strict). ``edit(clip, detections)``, where given,
    changes the reader's detections before they become tracks (the robustness report's perturbations)."""
    from pedstate.tracks.formats import READERS

    skips = None if settings.strict else {}
    detections = READERS[fmt](path, skips)
    if edit is not None:
        detections = edit(clip, detections)
    tracks, how = clip_tracks(detections, clip, settings, path, skips)
    return [t for t in tracks if len(t)], how, skips


def predict_clip(est, clip: str, fmt: str, path: Path, settings, edit=None) -> ClipPrediction:
    """One clip read (``read_clip``) and streamed through the estimator ``est``."""
    tracks, how, skips = read_clip(clip, fmt, path, settings, edit)
    probs, walking_states = stream_clip(est, tracks) if tracks else ([], [])
    if probs and not all(np.isfinite(p).all() for p in probs):
        raise InputError(settings.ckpt_path, "model output", f"non-finite p_walking on clip {clip} ({path})",
                         "the model is broken: use a checkpoint of a healthy run, or re-export it")
    return ClipPrediction(clip, fmt, Path(path), tracks, probs, walking_states, how, skips)


def predict_clips(clips, settings: PredictSettings, edit=None, est=None, level: int = logging.INFO,
                  note: str = "") -> Iterator[ClipPrediction]:
    """Every clip of ``clips`` ((name, format, path) as ``find_clips`` gives them) predicted in
    this process, clip after clip, by one estimator (``est``, else ``estimator(settings)``), with a
    log line for each (at ``level``, ``note`` at its end); ``edit`` as ``read_clip`` takes it."""
    est = estimator(settings) if est is None else est
    for k, (clip, fmt, path) in enumerate(clips, 1):
        prediction = predict_clip(est, clip, fmt, path, settings, edit)
        log.log(level, "[%d/%d] %s (%s): %s%s", k, len(clips), clip, fmt, prediction.account(), note)
        yield prediction


def write_predictions(out: Path, predictions: Iterable[ClipPrediction], key: str = "output") -> int:
    """predict's CSV of ``predictions`` at ``out`` (HEADER, then each clip's rows); returns the rows.
    Rows go to a temporary file renamed onto ``out`` only when every clip is done: an error leaves
    an existing file as it was, never a partial or emptied one."""
    n_rows = 0
    with replacing(out, key=key) as (tmp,), open(tmp, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(HEADER)
        for prediction in predictions:
            rows = prediction.rows()
            writer.writerows(rows)
            n_rows += len(rows)
    return n_rows


def predict_files(cfg: DictConfig) -> int:
    """Write ``cfg.output`` (HEADER's columns) for every clip under ``cfg.input``, in this
    process, clip after clip; returns the rows written. (``engine=dask`` spreads the clips over
    Dask workers instead: ``pedstate.prediction.corpus``.)"""
    clips, out, settings = prepare(cfg)
    est = estimator(settings)
    started, cpu = time.perf_counter(), time.process_time()
    n_rows = write_predictions(out, predict_clips(clips, settings, est=est))
    log.info("wrote %d rows to %s", n_rows, out)
    log.info("%s", throughput(len(clips), n_rows, time.perf_counter() - started, "1 process",
                              time.process_time() - cpu))
    return n_rows


def prepare(cfg: DictConfig):
    """The settings checked and the clips found, before any model is loaded: (clips, output path,
    ``PredictSettings``). A wrong path or setting fails at once, naming it."""
    settings = PredictSettings.of(cfg)
    clips = find_clips(Path(cfg.input), settings.format)
    out = Path(cfg.output)
    check_output(out, Path(cfg.input), clips)
    return clips, out, settings


def estimator(settings):
    """predict's estimator (``PredictSettings``; a config is read into them first):
    ``ckpt_path`` (a checkpoint or an export), else the shipped model."""
    from pedstate.online import OnlineEstimator

    s = settings if isinstance(settings, PredictSettings) else PredictSettings.of(settings)
    if s.ckpt_path:
        return OnlineEstimator.from_checkpoint(s.ckpt_path, s.backend, s.max_age, s.image_width, s.states)
    return OnlineEstimator.from_pretrained(s.backend, s.max_age, s.image_width, s.states)


ENGINES = ("local", "dask")


def engine_name(cfg) -> str:
    """``engine.name`` (``local`` where the config has no engine group), checked."""
    engine = cfg.get("engine") or {"name": "local"}
    name = engine.get("name", "local")
    if name not in ENGINES:
        raise InputError("config", "engine.name", f"unknown engine {name!r}", "choose engine=local or engine=dask")
    return name


def throughput(clips: int, rows: int, seconds: float, where: str, cpu_s: float | None = None) -> str:
    """One line for the log: clips/s and pedestrian-frames/s (rows/s) over ``seconds`` of wall
    time, the CPU time spent in the clips (``cpu_s``) and the load average.

    >>> throughput(200, 26000, 4.0, "2 workers", 7.5).split(": ")[1].split("; load")[0]
    '50.0 clips/s, 6500 pedestrian-frames/s; CPU time in the clips 7.50 s'
    """
    cpu = f"; CPU time in the clips {cpu_s:.2f} s" if cpu_s is not None else ""
    load = "; load average %.2f" % os.getloadavg()[0] if hasattr(os, "getloadavg") else ""
    return (f"predicted {clips} clips, {rows} pedestrian-frames in {seconds:.2f} s on {where}: "
            f"{clips / max(seconds, 1e-9):.1f} clips/s, {rows / max(seconds, 1e-9):.0f} pedestrian-frames/s{cpu}{load}")
