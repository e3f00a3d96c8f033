"""Checkpoints written whole or not at all, on any disk.

Lightning's own writer copies a finished checkpoint from the system's temporary directory onto
its final name, so a full run directory on another disk leaves a cut-off file under that name.
``AtomicCheckpointIO`` writes to ``.<name>.<pid>.tmp`` beside the target, flushes it to disk and
renames it: a checkpoint's final name only ever holds a whole file, and an earlier ``last.ckpt``
stays as it was when its successor cannot be written. A full disk or a failing one (ENOSPC,
EDQUOT, EIO) is an ``InputError`` naming the checkpoint, its temporary file removed.
"""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import Any

import torch
from lightning.pytorch.plugins.io import TorchCheckpointIO

from pedstate.atomic import disk_error


class AtomicCheckpointIO(TorchCheckpointIO):
    """``TorchCheckpointIO`` with local checkpoints written to a temporary name and renamed."""

    def save_checkpoint(self, checkpoint: dict[str, Any], path, storage_options: Any | None = None) -> None:
        if "://" in str(path):  # remote storage: Lightning's own (fsspec) writer
            return super().save_checkpoint(checkpoint, path, storage_options)
        if storage_options is not None:
            raise TypeError(f"{type(self).__name__} takes no storage_options")
        target = Path(path)
        tmp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
        buffer = io.BytesIO()
        torch.save(checkpoint, buffer)  # in memory first: torch reports a failed write as no OSError
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
            with open(tmp, "wb") as f:
                f.write(buffer.getbuffer())
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, target)
        except OSError as err:
            failure = disk_error(err, target, "checkpoint", "free space on its disk, then continue the run: "
                                 "python -m pedstate.train resume=<run dir>")
            if failure is None:
                raise
            raise failure from None
        finally:
            tmp.unlink(missing_ok=True)
