"""Training and scoring the motion-state network with Lightning."""

from __future__ import annotations

from functools import partial

import lightning as L
import torch
from lightning.pytorch.trainer.states import TrainerFn
from torch.nn.functional import cross_entropy

from pedstate.metrics import FrameMetrics
from pedstate.metrics.frame_metrics import COUNTS, majority_baseline
from pedstate.model import MotionStateNet
from pedstate.model.checkpoint import with_temperature
from pedstate.tracks.track import UNKNOWN

# What training windows show per epoch beside the loss (thresholded figures, no ranking).
TRAIN_METRICS = ("balanced_accuracy", "walking_recall", "standing_recall", "macro_f1")


class MotionStateModule(L.LightningModule):
    """Args:
        net: the network.
        optimizer: a partial taking ``params`` (Hydra ``_partial_: true``).
        scheduler: a partial taking ``optimizer``, or None.
        scheduler_interval: "step" (the paper's decay every 3000 updates) or "epoch".
        features: the feature configuration as a dict, stored in checkpoints.
        class_weights: per-class loss weights (standing, walking) or None.
        majority_class: the training set's majority, for the baseline on the test frames.
    """

    def __init__(self, net: MotionStateNet, optimizer: partial, scheduler: partial | None = None,
                 scheduler_interval: str = "step", features: dict | None = None,
                 class_weights: torch.Tensor | None = None, majority_class: int = 1):
        super().__init__()
        # Only plain data goes into checkpoints' hparams, so they load with weights_only=True.
        # The logger gets the run's whole config instead (pedstate.training.tensorboard).
        self.save_hyperparameters({"net": net.hparams(), "features": features or {},
                                   "scheduler_interval": scheduler_interval, "majority_class": majority_class},
                                  logger=False)
        self.net, self.optimizer, self.scheduler = net, optimizer, scheduler
        self.register_buffer("class_weights", class_weights, persistent=False)
        self.train_metrics, self.val_metrics, self.test_metrics = FrameMetrics(), FrameMetrics(), FrameMetrics()
        self.last_metrics: dict[str, dict] = {}  # each stage's latest epoch (not the sanity check's)

    def forward(self, batch):
        logits, _ = self.net(batch["features"], batch["mask"])
        return logits

    def loss(self, logits, labels):
        keep = labels != UNKNOWN
        if not keep.any():  # a batch with no labelled frame trains nothing, and is no NaN
            return logits.sum() * 0.0
        return cross_entropy(logits[keep], labels[keep], weight=self.class_weights)

    def training_step(self, batch, _):
        logits = self(batch)
        loss = self.loss(logits, batch["labels"])
        n = len(batch["labels"])
        self.log("train/loss_step", loss, prog_bar=True, batch_size=n)  # noisy: one batch each
        self.log("train/loss", loss, on_step=False, on_epoch=True, batch_size=n)  # the epoch's mean
        # cheap: the probabilities are at hand (training windows, dropout on, classes as balanced)
        self.train_metrics.update(logits.detach().softmax(-1)[..., 1], batch["labels"])
        return loss

    def on_train_epoch_end(self):
        self._log_metrics(self.train_metrics, "train", keep=TRAIN_METRICS)

    def _eval_step(self, batch, metrics, stage):
        logits = self(batch)
        self.log(f"{stage}/loss", self.loss(logits, batch["labels"]), batch_size=len(batch["labels"]),
                 sync_dist=True)
        metrics.update(logits.softmax(-1)[..., 1], batch["labels"])

    def validation_step(self, batch, _):
        self._eval_step(batch, self.val_metrics, "val")

    def test_step(self, batch, _):
        self._eval_step(batch, self.test_metrics, "test")

    def on_validation_epoch_end(self):
        self._log_metrics(self.val_metrics, "val", prog_bar=("balanced_accuracy",))

    def on_test_epoch_end(self):
        with self.test_metrics.sync_context():  # under DDP: every process's frames, not just its own
            _, targets = self.test_metrics.values()
        self.test_baseline = majority_baseline(targets, self.hparams.majority_class)
        self._log_metrics(self.test_metrics, "test")

    def _log_metrics(self, metrics, stage, prog_bar=(), keep=None):
        values = metrics.compute()
        metrics.reset()
        if self.trainer.sanity_checking:  # a couple of batches: neither a result nor a point on a chart
            return
        self.last_metrics[stage] = values
        for k, v in values.items():
            if k not in COUNTS and (keep is None or k in keep):
                self.log(f"{stage}/{k}", v, prog_bar=k in prog_bar, sync_dist=False)

    def on_save_checkpoint(self, checkpoint: dict) -> None:
        # Dropout draws from torch's global generator: keep it so a resumed run continues
        # exactly as an uninterrupted one would (data windows are seeded per epoch).
        checkpoint["torch_rng_state"] = torch.get_rng_state()

    def on_load_checkpoint(self, checkpoint: dict) -> None:
        # checkpoints from before the net's temperature buffer: no calibration (1.0); and a fit
        # (a resumed run) trains uncalibrated, as the run it continues did: the fit comes after it
        trainer = getattr(self, "_trainer", None)
        fitting = trainer is not None and trainer.state.fn == TrainerFn.FITTING
        for key in ("state_dict", "current_model_state"):  # the latter: the averaged-weights callback's
            if isinstance(checkpoint.get(key), dict):
                checkpoint[key] = with_temperature(checkpoint[key], "net.")
                if fitting:
                    checkpoint[key]["net.temperature"] = torch.tensor(1.0)
        if "torch_rng_state" in checkpoint:
            torch.set_rng_state(checkpoint["torch_rng_state"])

    def configure_optimizers(self):
        opt = self.optimizer(params=self.parameters())
        if self.scheduler is None:
            return opt
        return {"optimizer": opt, "lr_scheduler": {"scheduler": self.scheduler(optimizer=opt),
                                                   "interval": self.hparams.scheduler_interval}}
