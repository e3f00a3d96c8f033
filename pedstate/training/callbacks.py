"""Callbacks that keep a run resumable when it is stopped."""

from __future__ import annotations

import logging
from pathlib import Path

import lightning as L
from lightning.pytorch.callbacks import EMAWeightAveraging
from lightning.pytorch.trainer.states import TrainerFn
from lightning.pytorch.utilities.exceptions import SIGTERMException

log = logging.getLogger(__name__)


class CheckpointOnInterrupt(L.Callback):
    """On SIGTERM (a cluster's pre-emption, ``kill``) or Ctrl-C, write ``last.ckpt`` where it stands.

    Lightning turns SIGTERM into an exception at the next batch boundary, so the state saved
    is a consistent one. ``python -m pedstate.train resume=<run dir>`` continues from it.
    """

    def __init__(self, dirpath: str):
        self.dirpath = Path(dirpath)

    def on_exception(self, trainer: L.Trainer, pl_module: L.LightningModule, exception: BaseException) -> None:
        if not isinstance(exception, (SIGTERMException, KeyboardInterrupt)) or not trainer.training:
            return
        path = self.dirpath / "last.ckpt"
        trainer.save_checkpoint(path)
        run_dir = self.dirpath.parent
        log.warning("interrupted at epoch %d step %d; saved %s. Resume with: python -m pedstate.train resume=%s",
                    trainer.current_epoch, trainer.global_step, path, run_dir)


class BestEpoch(L.Callback):
    """Marks the best epoch so far on the charts: ``val/best_<monitor>`` and ``val/best_epoch`` each
    epoch, by the same rule as the checkpoint callback (``monitor``, ``mode``). Its state
    goes into checkpoints, so a resumed run keeps its best."""

    def __init__(self, monitor: str = "val/balanced_accuracy", mode: str = "max"):
        self.monitor, self.mode = monitor, mode
        self.best: float | None = None
        self.best_epoch: int | None = None

    def on_train_epoch_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        # after the epoch's validation, so the marks share its step with the epoch's other scalars
        value = trainer.callback_metrics.get(self.monitor)
        if value is None:
            return
        value = float(value)
        if self.best is None or (value > self.best if self.mode == "max" else value < self.best):
            self.best, self.best_epoch = value, trainer.current_epoch
        pl_module.log(f"val/best_{self.monitor.removeprefix('val/')}", self.best)
        pl_module.log("val/best_epoch", float(self.best_epoch))

    def state_dict(self) -> dict:
        return {"best": self.best, "best_epoch": self.best_epoch}

    def load_state_dict(self, state_dict: dict) -> None:
        self.best, self.best_epoch = state_dict["best"], state_dict["best_epoch"]


class LearningRate(L.Callback):
    """The learning rate once per epoch, as ``train/lr`` and as ``train/lr_factor`` (its fraction of
    the starting rate: 0.9 after one step of the paper's x0.9 decay reads where 9e-4 beside 1e-3
    does not). Nothing without a scheduler: a constant is not a chart."""

    def on_train_epoch_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if not trainer.lr_scheduler_configs or not trainer.optimizers:
            return
        group = trainer.optimizers[0].param_groups[0]
        lr = float(group["lr"])
        start = float(group.get("initial_lr", lr))  # set by torch's schedulers
        pl_module.log("train/lr", lr)
        pl_module.log("train/lr_factor", lr / start if start else 1.0)


class AveragedWeights(EMAWeightAveraging):
    """Lightning's exponential moving average of the weights, validated, checkpointed and tested.

    The parent restores a checkpoint's last-update weights (``current_model_state``) whenever it
    loads one while it still holds its average, as it does in ``trainer.test`` right after
    ``fit``: the test would then score other weights than the checkpoint's ``state_dict``, which
    export, predict and evaluate use. So only a resumed fit restores them.
    """

    def on_load_checkpoint(self, trainer, pl_module, checkpoint) -> None:
        if trainer.state.fn == TrainerFn.FITTING:
            super().on_load_checkpoint(trainer, pl_module, checkpoint)
