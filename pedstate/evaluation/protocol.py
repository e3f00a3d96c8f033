"""The evaluation protocol on one network: causal predictions -> metrics -> plots.

Shared by ``python -m pedstate.evaluate`` (a checkpoint, fresh data) and the end of a
training run (its best network on its test tracks, figures also sent to TensorBoard).
"""

from __future__ import annotations

import importlib.util
import logging
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from pedstate.errors import InputError
from pedstate.evaluation.coverage import LabelledFrames
from pedstate.evaluation.tensorboard import evaluation_scalars, frame_scalars, log_scalars, summary_writers
from pedstate.metrics.calibration import expected_calibration_error
from pedstate.metrics.frame_metrics import RANKING, array_metrics, confusion_matrix, defined, majority_baseline
from pedstate.metrics.slices import sliced_metrics
from pedstate.metrics.track_metrics import (TrackPrediction, by_track_position, flicker, frame_counts, scored_frames,
                                           transition_latency)
from pedstate.online.hysteresis import Hysteresis
from pedstate.prediction.batch import predict_features

log = logging.getLogger(__name__)


def state_metrics(preds: list[TrackPrediction], hysteresis: Hysteresis) -> dict:
    """Frame metrics, flicker and transition latency of the states ``hysteresis`` gives each track."""
    states = [replace(pr, p_walking=hysteresis.track(pr.p_walking).astype(np.float64)) for pr in preds]
    f = scored_frames(states)
    m = array_metrics(f["p"], f["y"], 0.5)
    return {"enter": hysteresis.enter, "leave": hysteresis.leave,
            "metrics": {k: v for k, v in m.items() if k not in RANKING},
            "transition_latency_frames": transition_latency(states), "flicker": flicker(states)}


def evaluate_predictions(preds: list[TrackPrediction], majority_class: int = 1, threshold: float = 0.5,
                         bins: int = 10, hysteresis: Hysteresis | None = None,
                         labelled: LabelledFrames | None = None) -> dict:
    """Every metric of the evaluation protocol, as one JSON-ready dict; with ``hysteresis``, also
    those of its states (``state_metrics``). With ``labelled`` (every labelled frame of pose files,
    ``preds`` being their predicted tracks) the frame metrics, majority baseline and confusion
    matrix count its frames without a prediction too (as wrong), the majority class is the
    labels', and ``metrics_predicted_frames`` and ``coverage`` say what the predicted ones alone
    score and how many there are; the rest need a probability, so are of the predicted frames."""
    labelled_scores = None if labelled is None else labelled.scores(threshold)
    f = scored_frames(preds)
    if len(f["y"]) == 0:
        raise InputError("data", "labels", "no scored frame (label walking/standing) in the evaluated tracks",
                         "evaluate tracks with walking or standing labels")
    metrics = array_metrics(f["p"], f["y"], threshold)
    own = labelled_scores or {
        "metrics": metrics,
        "majority_baseline": defined(majority_baseline(torch.from_numpy(f["y"]), majority_class)),
        "confusion_matrix": {"rows_truth_cols_predicted": ["standing", "walking"],
                             "counts": confusion_matrix(f["p"], f["y"], threshold)}}
    return {
        "tracks": len(preds),
        "frames": frame_counts(preds, len(f["y"])),
        "metrics": own["metrics"],
        "majority_baseline": own["majority_baseline"],
        "confusion_matrix": own["confusion_matrix"],
        "ece": expected_calibration_error(f["p"], f["y"], bins),
        "transition_latency_frames": transition_latency(preds, threshold),
        "flicker": flicker(preds, threshold),
        "track_start": by_track_position(preds, threshold),
        "threshold": threshold,
    } | ({} if f["height"] is None else
         {"slices": sliced_metrics(f["p"], f["y"], f["height"], f["occlusion"], threshold)}) \
      | ({} if hysteresis is None else {"hysteresis": state_metrics(preds, hysteresis)}) \
      | ({} if labelled_scores is None else
         {"metrics_predicted_frames": metrics, "coverage": own["coverage"], "majority_class": own["majority_class"]})


def write_plots(preds: list[TrackPrediction], result: dict, plot_dir: Path, writers=(), step: int = 0,
                timelines: int = 6, prefix: str = "test") -> list[str]:
    """PNG files of the evaluation (and the same figures to TensorBoard ``writers``, SummaryWriters
    or Lightning TensorBoard loggers, as ``<prefix>/<name>``); [] without matplotlib."""
    if importlib.util.find_spec("matplotlib") is None:
        log.warning("matplotlib is not installed (pip install 'pedstate[plots]'): no plots written")
        return []
    from pedstate.evaluation import plots

    f = scored_frames(preds)
    figures = {
        "confusion_matrix": plots.confusion_figure(result["confusion_matrix"]["counts"]),
        "pr_curve": plots.pr_figure(f["p"], f["y"], result["threshold"]),
        "reliability": plots.reliability_figure(f["p"], f["y"], result["ece"]),
        "timelines": plots.timelines_figure(preds, timelines, result["threshold"]),
    } | ({"slices": plots.slices_figure(result["slices"], result["threshold"])} if result.get("slices") else {})
    paths = [str(plots.save(fig, plot_dir / f"{name}.png")) for name, fig in figures.items()]
    for writer in summary_writers(writers):
        for name, fig in figures.items():
            writer.add_figure(f"{prefix}/{name}", fig, global_step=step, close=False)
        writer.flush()
    log.info("plots: %s", plot_dir)
    return paths


def evaluate(preds: list[TrackPrediction], out_dir: Path, majority_class: int = 1, threshold: float = 0.5,
             plots: bool = True, writers=(), step: int = 0, timelines: int = 6, hysteresis=None,
             prefix: str = "test") -> dict:
    """Metrics of ``preds`` (JSON-ready), plots written under ``out_dir/plots``; with TensorBoard
    ``writers``, every metric as a ``<prefix>/`` scalar and the figures beside them."""
    result = evaluate_predictions(preds, majority_class, threshold, hysteresis=hysteresis)
    log_scalars(writers, frame_scalars(result["metrics"], prefix) | evaluation_scalars(result, prefix), step)
    if plots:
        result["plots"] = write_plots(preds, result, Path(out_dir) / "plots", writers, step, timelines, prefix)
    return result


def score_features(net, tracks, batch_size: int = 64) -> dict:
    """``array_metrics`` of ``net`` on featurised tracks (e.g. the best checkpoint on a run's val tracks)."""
    probs = predict_features(net, [t.features for t in tracks], batch_size)
    p, y = np.concatenate(probs), np.concatenate([np.asarray(t.labels) for t in tracks])
    keep = y >= 0
    return array_metrics(p[keep], y[keep].astype(np.int64))


def after_training(net, dm, out_dir: Path, writers=(), step: int = 0, plots: bool = True, prefix: str = "test") -> dict:
    """The protocol on a training run's test tracks (already featurised by its datamodule); its
    figures beyond the frame metrics (which Lightning's test logged) as ``<prefix>/`` scalars and images."""
    tracks = dm.tracks["test"]
    if not any(np.any(t.labels >= 0) for t in tracks):
        log.warning("no scored test frame: no evaluation")
        return {}
    probs = predict_features(net, [t.features for t in tracks], dm.eval_batch_size)
    preds = [TrackPrediction(t.key, t.frames, p, t.labels, t.height, t.occlusion) for t, p in zip(tracks, probs)]
    result = evaluate(preds, out_dir, dm.majority_class, plots=False)
    log_scalars(writers, evaluation_scalars(result, prefix), step)
    if plots:
        try:  # a figure must never cost a finished run its metrics.json
            result["plots"] = write_plots(preds, result, Path(out_dir) / "plots", writers, step, prefix=prefix)
        except Exception as err:  # noqa: BLE001 (matplotlib and TensorBoard raise many types)
            log.warning("plots failed, metrics kept: %s: %s", type(err).__name__, err)
            result["plots_error"] = f"{type(err).__name__}: {err}"
    return result
