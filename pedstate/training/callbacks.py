"""The run's callbacks: the best checkpoint (ties broken), the best epoch on the charts, the
learning rate, a checkpoint on interrupt, averaged weights."""

from __future__ import annotations

import logging
from pathlib import Path

import lightning as L
import torch
from lightning.pytorch.callbacks import EMAWeightAveraging, ModelCheckpoint
from lightning.pytorch.trainer.states import TrainerFn
from lightning.pytorch.utilities.exceptions import SIGTERMException

from pedstate.rundir import LAST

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
        path = self.dirpath / LAST
        trainer.save_checkpoint(path)
        run_dir = self.dirpath.parent
        log.warning("interrupted at epoch %d step %d; saved %s. Resume with: python -m pedstate.train resume=%s",
                    trainer.current_epoch, trainer.global_step, path, run_dir)


def better(value: float, tie: float | None, best: float | None, best_tie: float | None, mode: str = "max") -> bool:
    """Whether an epoch with ``value`` (and tie-break ``tie``, lower is better: the validation loss)
    beats the best so far: a better value wins; on an equal value the lower tie-break, and where
    that is equal or unknown the later epoch (this one).

    >>> better(0.5, 0.40, 0.5, 0.69), better(0.5, 0.70, 0.5, 0.69), better(0.4, 0.1, 0.5, 0.69)
    (True, False, False)
    >>> better(0.5, None, 0.5, 0.69), better(0.3, 0.9, None, None), better(0.3, 0.9, 0.5, 0.1, mode="min")
    (True, True, True)
    """
    if best is None:
        return True
    if value != best:
        return value > best if mode == "max" else value < best
    return tie is None or best_tie is None or tie <= best_tie


def _float(metric) -> float | None:
    return None if metric is None else float(metric)


class BestCheckpoint(ModelCheckpoint):
    """Lightning's ModelCheckpoint, whose ties go to the lower ``tie_break`` metric (the validation
    loss), then to the later epoch (``better``), instead of to the earliest: a short run whose
    balanced accuracy stays at 0.500 (every frame one class) while its loss falls keeps its last
    such epoch, not its first. Resumes from checkpoints of ModelCheckpoint (the same state key)."""

    def __init__(self, *args, tie_break: str = "val/loss", **kwargs):
        super().__init__(*args, **kwargs)
        self.tie_break = tie_break
        self.tie_values: dict[str, float | None] = {}  # per kept checkpoint path

    @property
    def state_key(self) -> str:
        return super().state_key.replace(type(self).__qualname__, ModelCheckpoint.__qualname__, 1)

    def check_monitor_top_k(self, trainer: L.Trainer, current: torch.Tensor | None = None) -> bool:
        if current is None or self.save_top_k == -1 or len(self.best_k_models) < self.save_top_k:
            return super().check_monitor_top_k(trainer, current)
        kth = self.kth_best_model_path
        decision = better(float(current), _float(trainer.callback_metrics.get(self.tie_break)),
                          float(self.best_k_models[kth]), self.tie_values.get(kth), self.mode)
        return trainer.strategy.reduce_boolean_decision(decision)

    def _update_best_and_save(self, current, trainer, monitor_candidates) -> None:
        before = set(self.best_k_models)
        tie = _float(trainer.callback_metrics.get(self.tie_break))
        super()._update_best_and_save(current, trainer, monitor_candidates)
        self.tie_values = {p: (tie if p not in before else self.tie_values.get(p)) for p in self.best_k_models}

    @property
    def best_tie_value(self) -> float | None:
        """The tie-break metric (validation loss) of the best checkpoint, as logged at its epoch."""
        return self.tie_values.get(self.best_model_path)

    def state_dict(self) -> dict:
        return super().state_dict() | {"tie_values": dict(self.tie_values)}

    def load_state_dict(self, state_dict: dict) -> None:
        super().load_state_dict(state_dict)
        self.tie_values = dict(state_dict.get("tie_values", {}))


class BestEpoch(L.Callback):
    """Marks the best epoch so far on the charts: ``val/best_<monitor>`` and ``val/best_epoch`` each
    epoch, by the same rule as the checkpoint callback (``monitor``, ``mode``, ties to the lower
    ``tie_break``, then the later epoch: ``better``). Its state goes into checkpoints, so a resumed
    run keeps its best."""

    def __init__(self, monitor: str = "val/balanced_accuracy", mode: str = "max", tie_break: str = "val/loss"):
        self.monitor, self.mode, self.tie_break = monitor, mode, tie_break
        self.best: float | None = None
        self.best_tie: float | None = None
        self.best_epoch: int | None = None

    def on_train_epoch_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        # after the epoch's validation, so the marks share its step with the epoch's other scalars
        value = trainer.callback_metrics.get(self.monitor)
        if value is None:
            return
        value, tie = float(value), _float(trainer.callback_metrics.get(self.tie_break))
        if better(value, tie, self.best, self.best_tie, self.mode):
            self.best, self.best_tie, self.best_epoch = value, tie, trainer.current_epoch
        pl_module.log(f"val/best_{self.monitor.removeprefix('val/')}", self.best)
        pl_module.log("val/best_epoch", float(self.best_epoch))

    def state_dict(self) -> dict:
        return {"best": self.best, "best_tie": self.best_tie, "best_epoch": self.best_epoch}

    def load_state_dict(self, state_dict: dict) -> None:
        self.best, self.best_epoch = state_dict["best"], state_dict["best_epoch"]
        self.best_tie = state_dict.get("best_tie")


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
