"""Callbacks that keep a run resumable when it is stopped."""

from __future__ import annotations

import logging
from pathlib import Path

import lightning as L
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
