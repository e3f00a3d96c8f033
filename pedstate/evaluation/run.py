"""``python -m pedstate.evaluate``: a checkpoint + a data source -> metrics.json and plots."""

from __future__ import annotations

import logging
from contextlib import contextmanager
from dataclasses import asdict
from pathlib import Path

from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from pedstate.data.sources import check_poses_for
from pedstate.errors import InputError
from pedstate.evaluation.protocol import evaluate
from pedstate.metrics.format import NOT_AVAILABLE, format_metric
from pedstate.model.checkpoint import load_checkpoint
from pedstate.online.hysteresis import scored_band
from pedstate.prediction.batch import predict_tracks
from pedstate.run_config import trusted_run_config
from pedstate.rundir import RunDir
from pedstate.view.worst import evaluation_worst

log = logging.getLogger(__name__)


def data_config(cfg: DictConfig) -> DictConfig:
    """The configured data, else the data of the checkpoint's own training run."""
    if cfg.get("data") is not None:
        return cfg.data
    run_config = RunDir.of_checkpoint(cfg.ckpt_path).config
    if not run_config.is_file():
        raise InputError(cfg.ckpt_path, "data", f"no data given and no training config at {run_config}",
                         "pass data=default (the embedded data) or data=jaad data.root=/path/to/JAAD")
    log.info("data: as in %s", run_config)
    # Someone else's run directory runs no code: only the targets of pedstate's own configs.
    saved = trusted_run_config(run_config, fix="pass data=... on the command line (data=default for the embedded "
                               "data, or data=jaad data.root=/path/to/JAAD) instead of the run's own",
                               here={"paths.cache_dir": cfg.paths.cache_dir})  # this machine's cache, not the run's
    if saved.get("data") is None:
        raise InputError(run_config, "data", "the run's config names no data", "pass data=... on the command line")
    return saved.data


def load_subsets(cfg: DictConfig, data: DictConfig, features) -> dict:
    """The data source's subsets, after checking it has the poses the features need and the
    subset ``cfg.subset`` that is asked for."""
    source = instantiate(data)
    check_poses_for(source, features)
    subsets = source.load()
    if cfg.subset not in subsets:
        raise InputError(cfg.ckpt_path, "subset", f"data has no subset {cfg.subset!r}",
                         f"choose from {sorted(subsets)}")
    return subsets


def evaluate_checkpoint(cfg: DictConfig) -> float:
    """``python -m pedstate.evaluate``: the checkpoint (``ckpt_path``, else the shipped model's) on
    labelled pose files (``input=``, ``files``) or on a data source's subset; returns the
    balanced accuracy."""
    if not cfg.ckpt_path:
        from pedstate.locations import pretrained_checkpoint

        cfg.ckpt_path = str(pretrained_checkpoint())
    if cfg.get("input") is not None:  # labelled pose files instead of a data source
        from pedstate.evaluation.files import evaluate_files

        return evaluate_files(cfg)
    return evaluate_source(cfg)


def evaluate_source(cfg: DictConfig) -> float:
    """The checkpoint on the subset ``cfg.subset`` of the configured data (else its training run's):
    metrics.json, plots/, worst clips and TensorBoard events in the run directory."""
    if cfg.get("perturb"):
        raise InputError("config", "perturb", "the robustness report re-scores labelled pose files",
                         "pass input=<pose files> labels=<clip,track,frame,action CSV> with perturb=")
    net, features, hp = load_checkpoint(cfg.ckpt_path)
    data = data_config(cfg)
    tracks = load_subsets(cfg, data, features)[cfg.subset]
    preds = predict_tracks(net, tracks, features, cfg.batch_size)
    hysteresis = scored_band(cfg.threshold, cfg.get("hysteresis"))
    run = RunDir(cfg.paths.output_dir)
    views = track_views(tracks, preds, cfg.threshold)
    with tensorboard_writer(run.path, cfg) as writer:  # the training run's test group and figures, for this subset
        result = evaluate(preds, run.path, hp.get("majority_class", 1), cfg.threshold, cfg.plots, writers=[writer],
                          timelines=cfg.timelines, hysteresis=hysteresis, prefix=cfg.subset)
        result["worst_clips"] = evaluation_worst(cfg, run.path, views, writer)
    metrics = {"checkpoint": str(Path(cfg.ckpt_path).resolve()), "subset": cfg.subset,
               "data": OmegaConf.to_container(data, resolve=True), "features": asdict(features), **result}
    run.write_metrics(metrics)  # whole or absent, never half a file
    m, base, lat = result["metrics"], result["majority_baseline"], result["transition_latency_frames"]
    log.info("%s: %d tracks, %d frames scored; balanced accuracy %s (majority baseline %s), accuracy %.3f, "
             "walking recall %s, AUROC %s, ECE %.3f, transition latency median %s frames", cfg.subset, result["tracks"],
             int(m["frames"]), format_metric(m, "balanced_accuracy"), format_metric(base, "balanced_accuracy"), m["accuracy"],
             format_metric(m, "walking_recall"), format_metric(m, "auroc"), result["ece"],
             lat.get("median", NOT_AVAILABLE))
    if hysteresis is not None:
        h = result["hysteresis"]
        log.info("with hysteresis (enter %.2f, leave %.2f): balanced accuracy %s, state changes per 100 frames "
                 "%.2f (without: %.2f; truth %.2f)", h["enter"], h["leave"],
                 format_metric(h["metrics"], "balanced_accuracy"),
                 h["flicker"]["predicted_per_100"], result["flicker"]["predicted_per_100"],
                 h["flicker"]["truth_per_100"])
    if m.get("undefined"):
        log.warning("only one class among the scored frames: %s undefined", ", ".join(m["undefined"]))
    log.info("metrics: %s", run.metrics)
    return float(m.get("balanced_accuracy", float("nan")))


@contextmanager
def tensorboard_writer(out: Path, cfg: DictConfig):
    """A SummaryWriter into ``<out>/tensorboard``, the evaluated checkpoint and subset as its text."""
    from torch.utils.tensorboard import SummaryWriter

    writer = SummaryWriter(str(out / "tensorboard"))
    try:
        writer.add_text("evaluation", f"checkpoint `{Path(cfg.ckpt_path).resolve()}`, subset `{cfg.subset}`, "
                                      f"threshold {cfg.threshold:g}", 0)
        yield writer
    finally:
        writer.close()


def track_views(tracks, preds, threshold: float) -> dict:
    """{video: the viewer's tracks} of batch predictions (state: p_walking at the threshold)."""
    from collections import defaultdict

    from pedstate.view.track import TrackView

    views = defaultdict(list)
    for t, pr in zip(tracks, preds):
        views[t.video].append(TrackView(t.track_id, t.frames, t.keypoints, pr.p_walking,
                                        pr.p_walking >= threshold, t.labels))
    return views

