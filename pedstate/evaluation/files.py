"""Evaluation on any labelled pose files:
``python -m pedstate.evaluate ckpt_path=... input=<pose files> labels=<CSV> [group_by=<regex>]``.

One way through: the config read once (``FilesJob``); the labels (``tracks.labels``) and the clips;
the clips predicted by predict's own function (``prediction.stream.predict_clips``: the same
causal predictions, written to ``predictions.csv`` in predict's format); the protocol on them,
counting the labelled frames without a prediction as wrong (``coverage``); per clip group
(``groups``), under perturbations (``robustness``); then the outputs (``files_report``).
The majority baseline answers the labels' majority class. Calibration, latency, flicker, slices
and the curves need a probability, so they are over the predicted labelled frames.
"""

from __future__ import annotations

import logging
import re
from dataclasses import dataclass
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from pedstate.errors import InputError
from pedstate.evaluation.coverage import LabelledFrames
from pedstate.evaluation.files_report import report
from pedstate.evaluation.groups import group_rows
from pedstate.evaluation.joined import probabilities, scored_tracks
from pedstate.evaluation.protocol import evaluate_predictions
from pedstate.evaluation.robustness import perturbation_names, perturbed_scores
from pedstate.online.hysteresis import Hysteresis, scored_band
from pedstate.prediction.inputs import find_clips
from pedstate.prediction.settings import PredictSettings
from pedstate.prediction.stream import predict_clips, write_predictions
from pedstate.rundir import RunDir
from pedstate.tracks.labels import read_labels

log = logging.getLogger(__name__)
WORST_KEYS = ("worst_clips", "worst_clips_video", "plots", "threshold", "image_width")


@dataclass(frozen=True)
class FilesJob:
    """What ``evaluate input=... labels=...`` reads of its config, checked before any file is read."""

    input: Path
    labels: Path
    run: RunDir
    predict: PredictSettings  # reading, linking, the model and its state column, as predict's
    threshold: float
    band: Hysteresis | None  # the hysteresis scored beside the threshold
    group_by: str | None
    pattern: re.Pattern | None
    perturb: list[str]
    perturb_seed: int
    source_fps: float
    plots: bool
    timelines: int
    worst: DictConfig  # what the worst clips' sheets read (view.worst.evaluation_worst)

    @classmethod
    def of(cls, cfg: DictConfig) -> FilesJob:
        if not cfg.get("labels"):
            raise InputError(cfg.input, "labels", "input= needs labels=", "pass labels=<CSV: clip,track,frame,action>")
        pattern = None
        if cfg.get("group_by"):
            try:
                pattern = re.compile(cfg.group_by)
            except re.error as err:
                raise InputError(cfg.group_by, "group_by", f"not a regular expression ({err})") from None
        settings = PredictSettings.of(cfg)
        return cls(Path(cfg.input), Path(cfg.labels), RunDir(cfg.paths.output_dir), settings, cfg.threshold,
                   scored_band(cfg.threshold, cfg.get("hysteresis")), cfg.get("group_by"), pattern,
                   perturbation_names(cfg.get("perturb")),  # an unknown name fails before any prediction
                   int(cfg.get("perturb_seed", 0)), float(cfg.get("source_fps", 30)), bool(cfg.plots), cfg.timelines,
                   OmegaConf.masked_copy(cfg, [k for k in WORST_KEYS if k in cfg]))


def evaluate_files(cfg: DictConfig) -> float:
    """``python -m pedstate.evaluate input=... labels=...``: metrics.json, predictions.csv, plots/ and
    TensorBoard events in the run directory; returns the balanced accuracy."""
    job = FilesJob.of(cfg)
    job.run.path.mkdir(parents=True, exist_ok=True)
    label_skips: dict = {}
    labels = read_labels(job.labels, job.predict.strict, label_skips)
    clips = find_clips(job.input, job.predict.format)
    unknown = sorted({clip for clip, _, _ in labels} - {c for c, _, _ in clips})
    if unknown:
        raise InputError(job.labels, "clip", f"{len(unknown)} labelled clip(s) not in input {job.input}: "
                         f"{', '.join(unknown[:10])}{' ...' if len(unknown) > 10 else ''}",
                         "pass an input that holds them, or remove their rows")
    predictions = list(predict_clips(clips, job.predict))
    write_predictions(job.run.predictions, predictions, key="predictions")
    frames = LabelledFrames.of(labels, probabilities(predictions))
    if not frames.have.any():
        raise InputError(job.labels, "labels", "no labelled frame has a prediction",
                         "check that clip names, track ids and frame numbers match the pose files")
    preds, views = scored_tracks(predictions, labels)
    result = evaluate_predictions(preds, threshold=job.threshold, hysteresis=job.band, labelled=frames)
    if label_skips:
        log.warning("skipped label rows: %s (strict=true makes them errors)", label_skips)
        result["skipped_labels"] = label_skips
    if job.pattern is not None:
        result["groups"] = {"pattern": job.group_by, "rows": group_rows(frames, job.pattern, job.threshold)}
    if job.perturb:
        result["robustness"] = perturbed_scores(clips, job.predict, labels, frames, job.pattern, job.threshold,
                                                job.perturb, job.perturb_seed, job.source_fps)
    report(job, preds, views, result)
    return float(result["metrics"].get("balanced_accuracy", float("nan")))
