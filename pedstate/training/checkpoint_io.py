"""Checkpoints written whole or not at all, on any disk.

Lightning's own writer copies a finished checkpoint from the system's temporary directory onto
its final name, so a full run directory on another disk leaves a cut-off file under that name.
``AtomicCheckpointIO`` writes to ``.<name>.<pid>.tmp`` beside the target, flushes it to disk and
renames it (``pedstate.atomic.replacing``): a checkpoint's final name only ever holds a whole
file, and an earlier ``last.ckpt`` stays as it was when its successor cannot be written. A full
disk or a failing one (ENOSPC, EDQUOT, EIO) is an ``InputError`` naming the checkpoint, its
temporary file removed.
"""

from __future__ import annotations

import io
from typing import Any

import torch
from lightning.pytorch.plugins.io import TorchCheckpointIO

from pedstate.atomic import write_bytes

FULL_DISK_FIX = "free space on its disk, then continue the run: python -m pedstate.train resume=<run dir>"


class AtomicCheckpointIO(TorchCheckpointIO):
    """``TorchCheckpointIO`` with local checkpoints written to a temporary name and renamed."""

    def save_checkpoint(self, checkpoint: dict[str, Any], path, storage_options: Any | None = None) -> None:
        if "://" in str(path):  # remote storage: Lightning's own (fsspec) writer
            return super().save_checkpoint(checkpoint, path, storage_options)
        if storage_options is not None:
            raise TypeError(f"{type(self).__name__} takes no storage_options")
        buffer = io.BytesIO()
        torch.save(checkpoint, buffer)  # in memory first: torch reports a failed write as no OSError
        # other errors than the disk's are Lightning's to report, as with its own writer
        write_bytes(path, buffer.getbuffer(), "checkpoint", fix=FULL_DISK_FIX, fsync=True, only_disk=True)
