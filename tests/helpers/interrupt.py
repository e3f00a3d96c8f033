"""A callback that stops a training run at a chosen batch with a real signal, for the resume tests."""

from __future__ import annotations

import os
import signal

import lightning as L


class SignalAt(L.Callback):
    """Sends this process ``sig`` (SIGTERM, SIGKILL) when batch ``batch`` (counted from 1) of
    epoch ``epoch`` has trained; only in a run started afresh, so its resumption runs through."""

    def __init__(self, epoch: int, batch: int, sig: str = "SIGTERM"):
        self.epoch, self.batch, self.sig = epoch, batch, getattr(signal, sig)

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx) -> None:
        if trainer.ckpt_path is None and trainer.current_epoch == self.epoch and batch_idx + 1 == self.batch:
            os.kill(os.getpid(), self.sig)
