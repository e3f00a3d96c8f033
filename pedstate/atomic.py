"""Results written whole or not at all: temporary names beside the targets, renamed when complete.

A command that fails half-way (bad input, a full disk, Ctrl-C) leaves the files that were there
before untouched and no partial file behind; a reader never sees half a file. Several files
written together (an export's .onnx/.json/.npz) are all written first and renamed only once
every one is complete, so a failure leaves no mix of old and new.

Example:
    >>> import tempfile
    >>> out = Path(tempfile.mkdtemp()) / "preds.csv"
    >>> _ = out.write_text("old")
    >>> try:
    ...     with replacing(out) as (tmp,):
    ...         _ = tmp.write_text("half")
    ...         raise KeyboardInterrupt
    ... except KeyboardInterrupt:
    ...     pass
    >>> out.read_text(), sorted(p.name for p in out.parent.iterdir())
    ('old', ['preds.csv'])
    >>> with replacing(out) as (tmp,):
    ...     _ = tmp.write_text("new")
    >>> out.read_text()
    'new'
"""

from __future__ import annotations

import errno
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from pedstate.errors import DiskError, InputError

# The errors that say the disk, not the path, is at fault.
DISK_ERRORS = {errno.ENOSPC: "disk full", errno.EDQUOT: "disk quota exceeded", errno.EIO: "disk error"}


def disk_error(err: BaseException, path=None, key: str = "output",
               fix: str = "free space on that disk, or write to another one") -> DiskError | None:
    """A ``DiskError`` for an ``OSError`` of a full, over-quota or failing disk; None for any other error.

    >>> disk_error(OSError(errno.ENOSPC, "No space left on device"), "run/last.ckpt", "checkpoint").problem
    'disk full (No space left on device)'
    >>> disk_error(OSError(errno.EACCES, "Permission denied")) is None
    True
    """
    if not isinstance(err, OSError) or err.errno not in DISK_ERRORS:
        return None
    return DiskError(path or err.filename or "disk", key, f"{DISK_ERRORS[err.errno]} ({err.strerror})", fix)


def writable(target: Path, key: str = "output") -> Path:
    """``target`` as an absolute path whose directory exists and may be written; an InputError
    naming ``key`` otherwise (a directory in its place, a file in the way, no permission)."""
    target = Path(target).absolute()
    if target.is_dir():
        raise InputError(target, key, "is a directory", f"pass {key}=<directory>/<file name>")
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:  # a file where a directory should be, or no permission
        raise InputError(target, key, f"cannot create its directory ({err.strerror})",
                         f"choose a {key} path in a writable directory") from None
    if not os.access(target.parent, os.W_OK | os.X_OK):
        raise InputError(target, key, f"directory {target.parent} is not writable",
                         f"choose a {key} path in a writable directory")
    return target


@contextmanager
def replacing(*targets: Path, key: str = "output") -> Iterator[list[Path]]:
    """Temporary paths beside ``targets``; renamed onto them when the block completes, removed
    if it raises. Raises InputError (naming ``key``) where a target cannot be written."""
    targets = [writable(t, key) for t in targets]
    temps = [t.with_name(f".{t.name}.{os.getpid()}.tmp") for t in targets]
    try:
        yield temps
        for tmp, target in zip(temps, targets):
            os.replace(tmp, target)
    except OSError as err:
        if err.filename is not None and str(err.filename) not in {str(p) for p in temps + targets}:
            raise  # not ours: an input the block read
        fix = f"choose a {key} path on a writable disk with free space"
        raise disk_error(err, err.filename or targets[0], key, fix) or InputError(
            err.filename or targets[0], key, f"cannot be written ({err.strerror})", fix) from None
    finally:
        for tmp in temps:
            tmp.unlink(missing_ok=True)
