"""One training run from a composed config: data -> model -> fit -> test -> outputs."""

from __future__ import annotations

import logging
import math
import time
import warnings
from dataclasses import asdict
from pathlib import Path

import lightning as L
import torch
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from pedstate.data import PoseDataModule
from pedstate.data.sources import check_poses_for
from pedstate.errors import DivergedError, InputError
from pedstate.evaluation.calibrate import calibrate_checkpoint
from pedstate.evaluation.calibrate import describe as describe_calibration
from pedstate.evaluation.protocol import after_training as evaluate_after_training
from pedstate.evaluation.protocol import score_features
from pedstate.evaluation.tensorboard import summary_writers
from pedstate.metrics.frame_metrics import defined
from pedstate.model.checkpoint import load_checkpoint
from pedstate.overrides import parse
from pedstate.run_config import trusted_run_config
from pedstate.rundir import RunDir
from pedstate.training.checkpoint_io import AtomicCheckpointIO
from pedstate.training.lifecycle import DIVERGED_LOSS, recorded
from pedstate.training.module import MotionStateModule
from pedstate.training.summary import run_summary
from pedstate.training.tensorboard import end_session, results_tag, session_name, start_session

log = logging.getLogger(__name__)
# Noise that says nothing about the run: a deprecation inside Lightning, and small epochs.
warnings.filterwarnings("ignore", message=r".*isinstance\(treespec, LeafSpec\)")
warnings.filterwarnings("ignore", message=r"The number of training batches .* is smaller than the logging interval")
# Lightning cannot see that the training loader resumes mid-epoch (PoseDataModule.state_dict does).
warnings.filterwarnings("ignore", message=r"You're resuming from a checkpoint that ended before the epoch ended")


def datamodule_and_module(cfg: DictConfig) -> tuple[PoseDataModule, MotionStateModule]:
    features = instantiate(cfg.features)
    source = instantiate(cfg.data)
    check_poses_for(source, features)
    dm = instantiate(cfg.loader)(source, features, seed=cfg.seed)
    dm.setup()
    module = instantiate(cfg.module, net={"group_dims": dm.group_dims}, features=asdict(features),
                         class_weights=dm.class_weights(), majority_class=dm.majority_class)
    check_optimizer(module.optimizer, module.net)
    return dm, module


def check_optimizer(factory, net) -> None:
    """Build the optimizer once before training, so that a bad setting (``optimizer.lr=fast``, a
    negative lr or weight decay) is one message naming the key, not torch's traceback mid-fit."""
    try:
        factory(net.parameters())
    except (TypeError, ValueError) as err:
        raise InputError("config", "optimizer", f"cannot be built from these settings ({err})",
                         "optimizer.lr and optimizer.weight_decay must be numbers, lr > 0, weight_decay >= 0") from None


def check_max_epochs(value, init_weights: bool = False) -> None:
    """``trainer.max_epochs`` is a whole number >= 1: Lightning reads -1 as "for ever" and null as
    1000, and a text or 1e9 would be its traceback mid-start. 0 only beside ``init_weights``: a
    run that tests the weights it starts from.

    >>> check_max_epochs(60), check_max_epochs(0, init_weights=True)
    (None, None)
    >>> check_max_epochs(-1)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pedstate.errors.InputError: config: trainer.max_epochs: must be a whole number >= 1, got -1 ...
    """
    if type(value) is not int or value < (0 if init_weights else 1):
        raise InputError("config", "trainer.max_epochs", f"must be a whole number >= 1, got {value!r}",
                         "e.g. trainer.max_epochs=60 (0 only with init_weights=: a run that tests those weights)")


def resumed(cfg: DictConfig, overrides: list[str]) -> DictConfig:
    """The stopped run's own config, with the command line's plain key=value overrides on top."""
    run = Path(cfg.resume)
    saved, last = RunDir(run).config, RunDir(run).last_checkpoint
    if not saved.is_file():
        raise InputError(run, "resume", "no config.yaml here: not a pedstate run directory",
                         "pass resume=outputs/train/runs/<run>")
    if not last.is_file():
        raise InputError(run, "resume", "no checkpoints/last.ckpt: the run stopped before its first checkpoint",
                         "start it again without resume")
    given = [o for o in parse(overrides) if o.key_or_group != "resume" and not o.key_or_group.startswith("hydra.")]
    extra = [o.input_line.lstrip("+") for o in given]
    groups = [o.input_line.lstrip("+") for o in given if "." not in o.key_or_group]
    if groups:
        raise InputError(run, "resume", f"cannot change config groups or top-level keys of a run: {groups}",
                         "resume with plain key=value overrides only, e.g. trainer.max_epochs=100")
    # Someone else's run directory runs no code: only the targets of pedstate's own configs, or
    # those the command line itself sets (key._target_=...).
    # Moved or copied from elsewhere, it writes into its directory here and this machine's cache.
    here = {"paths.output_dir": cfg.paths.output_dir, "paths.cache_dir": cfg.paths.cache_dir}
    base = trusted_run_config(saved, vouched=frozenset(o.key_or_group for o in given), here=here,
                              fix="a run directory's config.yaml may only build pedstate's own objects; if you trust "
                              "this run, vouch for that key on the command line (+<key>=<its value>), or start a "
                              "new run")
    if "module" not in base or "_target_" not in base.get("loader", {}):
        raise InputError(saved, "module", "written by an earlier pedstate, whose loader and module groups built "
                         "no objects", "start the run again without resume")
    merged = OmegaConf.merge(base, OmegaConf.from_dotlist(extra))
    merged.resume, merged.ckpt_path = str(run), str(last)
    return merged


def check_checkpoint(ckpt_path: str, module: MotionStateModule):
    """A checkpoint from another feature configuration or network shape cannot serve this run:
    say so plainly. Returns its network."""
    net, _, hp = load_checkpoint(ckpt_path)
    if hp["features"] != module.hparams.features:
        raise InputError(ckpt_path, "hyper_parameters.features",
                         f"checkpoint was trained with features {hp['features']}, this run uses {module.hparams.features}",
                         "use the same features=... as the checkpoint's run")
    if net.hparams() != module.net.hparams():
        raise InputError(ckpt_path, "hyper_parameters.net",
                         f"checkpoint's network is {net.hparams()}, this run's is {module.net.hparams()}",
                         "use the same model.* settings as the checkpoint's run")
    return net


@recorded  # status.json in the run dir: running / completed / failed (pedstate.training.lifecycle)
def train(cfg: DictConfig, overrides: list[str] = ()) -> float | None:
    started = time.time()
    if cfg.get("resume"):
        cfg = resumed(cfg, list(overrides))
        log.info("resuming %s from %s", cfg.resume, cfg.ckpt_path)
    out = Path(cfg.paths.output_dir)
    run = RunDir(out)
    check_max_epochs(cfg.trainer.get("max_epochs"), init_weights=bool(cfg.get("init_weights")))
    L.seed_everything(cfg.seed, workers=True)
    if not cfg.get("resume"):
        run.write_config(OmegaConf.to_yaml(cfg, resolve=True))
    dm, module = datamodule_and_module(cfg)
    if cfg.get("init_weights"):
        if cfg.ckpt_path:
            raise InputError("config", "init_weights",
                             "init_weights and ckpt_path both given: init_weights starts a new run "
                             "from a checkpoint's weights, ckpt_path continues its training", "pass one of them")
        # a new run from another run's network (pretrain on one source, fine-tune on another)
        module.net.load_state_dict(check_checkpoint(cfg.init_weights, module).state_dict())
        if cfg.trainer.max_epochs:  # trained uncalibrated, fitted again after training; 0 epochs tests it as it is
            module.net.temperature.fill_(1.0)
        log.info("initial weights from %s", cfg.init_weights)
    if cfg.ckpt_path and cfg.ckpt_path != "last":
        check_checkpoint(cfg.ckpt_path, module)
    loggers = list(instantiate(cfg.logger).values()) if cfg.get("logger") else []
    callbacks = list(instantiate(cfg.callbacks).values()) if cfg.get("callbacks") else []
    # checkpoints whole or not at all under their names, on any disk (a full one is one message)
    trainer: L.Trainer = instantiate(cfg.trainer, logger=loggers, callbacks=callbacks, plugins=[AtomicCheckpointIO()])
    log.info("run directory: %s", out)
    # the HPARAMS session, open (and shown) while the run trains
    start_session(loggers, cfg, overrides, name=session_name(out))
    trainer.fit(module, datamodule=dm, ckpt_path=cfg.ckpt_path, weights_only=True)
    loss = trainer.callback_metrics.get("val/loss")
    if loss is not None and not (math.isfinite(float(loss)) and float(loss) < DIVERGED_LOSS):
        moved = run.set_checkpoints_aside() if trainer.is_global_zero else None
        raise DivergedError(f"training diverged: val/loss is {float(loss)}; its checkpoints were moved to {moved} "
                            "so that none is used by mistake; lower optimizer.lr or check the features for outliers")

    ckpt = trainer.checkpoint_callback
    best = ckpt.best_model_path if ckpt else ""
    metrics = {"run_dir": str(out), "best_checkpoint": best, "best_epoch": checkpoint_epoch(best),
               "epochs": trainer.current_epoch,
               # the last epoch's validation metrics, and every one of the best checkpoint's
               "val": defined(module.last_metrics.get("val", {}) | stage_loss(trainer, "val")),
               "best_val": best_validation(ckpt, dm) if trainer.is_global_zero else {}}
    if cfg.get("calibrate", True) and best:
        if trainer.is_global_zero:  # into the best checkpoint, before it is tested and exported
            metrics["calibration"] = calibrate(best, dm, test=cfg.test)
            last = run.last_checkpoint  # exported too: its own weights, its own fit
            if metrics["calibration"] and last.is_file() and last.resolve() != Path(best).resolve():
                last_fit = calibrate(last, dm, test=False)
                metrics["calibration"]["last_checkpoint_temperature"] = last_fit.get("temperature")
        trainer.strategy.barrier()  # the other processes test the checkpoint once it is written
    if cfg.test:
        trainer.test(module, datamodule=dm, ckpt_path=best or None, weights_only=True)
        metrics["tested_checkpoint"] = best or "the last epoch's weights (no best checkpoint was written)"
        metrics["test"] = defined(module.last_metrics["test"] | stage_loss(trainer, "test"))
        metrics["majority_baseline"] = defined(module.test_baseline)
        if trainer.is_global_zero:  # extra test metrics + plots, also to TensorBoard (pedstate.evaluation)
            evaluation = evaluate_after_training(module.net, dm, out, summary_writers(loggers),
                                                 trainer.global_step, plots=cfg.get("plots", True),
                                                 prefix=results_tag("test"))
            # its frame metrics are "test" and "majority_baseline" above (the same whole tracks)
            metrics["evaluation"] = {k: v for k, v in evaluation.items() if k not in ("metrics", "majority_baseline")}
    if trainer.is_global_zero:
        run.write_metrics(metrics)
        summary = run_summary(metrics, time.time() - started, cfg.objective)
        end_session(loggers, metrics, trainer.global_step, summary)
        log.info("metrics: %s", run.metrics)
        log.info("TensorBoard: tensorboard --logdir %s", out)
        for line in summary.splitlines():
            log.info("summary: %s", line)
    name = cfg.objective.removeprefix("val/")
    if name in metrics["best_val"].get("undefined", ()):
        log.warning("objective %s undefined: the validation frames hold one class only", name)
        return None
    objective = metrics["best_val"].get(name, metrics["val"].get(name))
    return None if objective is None or math.isnan(objective) else float(objective)


def best_validation(ckpt, dm) -> dict:
    """Every validation metric of the best checkpoint (the callback keeps only the one it follows,
    which stays, as the callback saw it, where rescoring has no such metric, e.g. val/loss)."""
    if not (ckpt and ckpt.best_model_path and ckpt.best_model_score is not None):
        return {}
    name, kept = (ckpt.monitor or "").removeprefix("val/"), float(ckpt.best_model_score)
    if getattr(ckpt, "tie_break", None) == "val/loss" and ckpt.best_tie_value is not None:
        kept_loss = {"loss": ckpt.best_tie_value}  # as logged at that epoch (rescoring has no loss)
    else:
        kept_loss = {}
    if not dm.tracks.get("val"):
        return {name: kept} | kept_loss
    net, _, _ = load_checkpoint(ckpt.best_model_path)
    scores = score_features(net, dm.tracks["val"], dm.eval_batch_size)
    if name in scores and abs(scores[name] - kept) > 1e-4:
        log.warning("best checkpoint rescored on val: %s %.6f, during training %.6f", name, scores[name], kept)
    return {name: kept} | scores | kept_loss


def calibrate(ckpt: str | Path, dm, test: bool = True) -> dict:
    """Fit a checkpoint's temperature on the validation tracks and store it there (a resumed run
    trains from its last.ckpt at temperature 1.0: ``MotionStateModule.on_load_checkpoint``); {}
    (and a warning) where the validation frames cannot fit one (none, or one class only)."""
    try:
        result = calibrate_checkpoint(ckpt, dm.tracks.get("val") or [], dm.eval_batch_size,
                                      also={"test": dm.tracks.get("test")} if test else None)
    except InputError:  # a full disk, an unreadable checkpoint: the run's error, not a missing fit
        raise
    except ValueError as err:  # the validation frames hold one class only, or none
        log.warning("no calibration: %s", err)
        return {}
    log.info("calibration of %s: %s", Path(ckpt).name, describe_calibration(result))
    return {"fitted_on": "val"} | {k: v for k, v in result.items() if k != "checkpoint"}


def stage_loss(trainer: L.Trainer, stage: str) -> dict:
    """The stage's mean loss as Lightning logged it (frame metrics come from the module)."""
    loss = trainer.callback_metrics.get(f"{stage}/loss")
    return {} if loss is None else {"loss": float(loss)}


def checkpoint_epoch(path: str) -> int | None:
    """The epoch a checkpoint was written at (Lightning records it), None without one."""
    if not path:
        return None
    return int(torch.load(path, map_location="cpu", weights_only=True)["epoch"])

