"""``python -m pedstate.calibrate``: a checkpoint + its data's validation subset -> the checkpoint
with its temperature fitted, and metrics.json with the calibration error before and after."""

from __future__ import annotations

import logging
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from pedstate.errors import InputError
from pedstate.evaluation.calibrate import calibrate_checkpoint, describe, drifted
from pedstate.evaluation.run import data_config, load_subsets
from pedstate.model.checkpoint import load_checkpoint
from pedstate.run_config import trusted_run_config
from pedstate.rundir import RunDir
from pedstate.sequences import TrackFeatures

log = logging.getLogger(__name__)


def checkpoint_data(cfg: DictConfig) -> DictConfig:
    """``data=`` as given; else the data of the config.yaml beside the checkpoint (the shipped
    model's layout), else of its training run's (``<run>/checkpoints/x.ckpt`` -> ``<run>/config.yaml``)."""
    beside = RunDir(Path(cfg.ckpt_path).resolve().parent).config
    if cfg.get("data") is None and beside.is_file():
        saved = trusted_run_config(beside, fix="pass data=... on the command line instead of the checkpoint's own",
                                   here={"paths.cache_dir": cfg.paths.cache_dir})
        if saved.get("data") is not None:
            log.info("data: as in %s", beside)
            return saved.data
    return data_config(cfg)


def calibrate_from_config(cfg: DictConfig) -> float:
    """Fit, write ``cfg.output``, and this run's metrics.json; returns the temperature."""
    if not cfg.ckpt_path:
        from pedstate.locations import pretrained_checkpoint

        cfg.ckpt_path = str(pretrained_checkpoint())
    _, features, _ = load_checkpoint(cfg.ckpt_path)  # refuses a broken checkpoint before any data is built
    data = checkpoint_data(cfg)
    subsets = load_subsets(cfg, data, features)
    featurised = lambda tracks: [TrackFeatures.of(t, features, flip=False) for t in tracks]  # noqa: E731
    also = {name: featurised(subsets[name]) for name in cfg.get("report_on") or ()
            if name in subsets and name != cfg.subset}
    fitted = list(subsets[cfg.subset])
    if cfg.get("drift"):
        fitted += drifted(fitted, seed=int(cfg.get("seed", 0)))
    try:
        result = calibrate_checkpoint(cfg.ckpt_path, featurised(fitted), cfg.batch_size, also, cfg.output)
    except ValueError as err:  # one class only, or no labelled frame
        raise InputError(cfg.ckpt_path, "subset", f"{cfg.subset}: {err}", "pass a subset with walking and standing "
                         "frames (subset=val) or other data (data=...)") from None
    out = RunDir(cfg.paths.output_dir)
    metrics = {"checkpoint": str(Path(cfg.ckpt_path).resolve()), "output": str(Path(cfg.output).resolve()),
               "data": OmegaConf.to_container(data, resolve=True),
               "fitted_on": cfg.subset + ("+drifted" if cfg.get("drift") else ""),
               **{k: v for k, v in result.items() if k != "checkpoint"}}
    out.write_metrics(metrics)
    log.info("calibration: %s", describe(result, metrics["fitted_on"]))
    log.info("wrote %s; export it again to carry the temperature: python -m pedstate.export ckpt_path=%s "
             "output=<dir>/model.onnx", cfg.output, cfg.output)
    log.info("metrics: %s", out.metrics)
    return result["temperature"]
