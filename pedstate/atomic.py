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

A directory (a cache entry of many files, a generated dataset) is built under a temporary name
and put in place whole by ``publish_dir``.
"""

from __future__ import annotations

import errno
import os
import shutil
from collections.abc import Callable, Iterator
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


def writable(target: Path, key: str = "output", fix: str | None = None) -> Path:
    """``target`` as an absolute path whose directory exists and may be written; an InputError
    naming ``key`` otherwise (a directory in its place, a file in the way, no permission; a
    DiskError, with ``fix``, where the disk is full)."""
    target = Path(target).absolute()
    if target.is_dir():
        raise InputError(target, key, "is a directory", f"pass {key}=<directory>/<file name>")
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:  # a file where a directory should be, or no permission
        raise disk_error(err, target, key, fix or f"choose a {key} path on a writable disk with free space") or \
            InputError(target, key, f"cannot create its directory ({err.strerror})",
                       f"choose a {key} path in a writable directory") from None
    if not os.access(target.parent, os.W_OK | os.X_OK):
        raise InputError(target, key, f"directory {target.parent} is not writable",
                         f"choose a {key} path in a writable directory")
    return target


@contextmanager
def replacing(*targets: Path, key: str = "output", fix: str | None = None, fsync: bool = False,
              only_disk: bool = False) -> Iterator[list[Path]]:
    """Temporary paths beside ``targets``; renamed onto them when the block completes, removed
    if it raises. Raises InputError (naming ``key``; ``fix``: what to do instead of the default
    advice) where a target cannot be written, a DiskError where its disk is full or failing.

    ``fsync``: each file reaches the disk before its rename, so a power cut leaves the old file or
    the new one under the name, never an empty one (caches, checkpoints). ``only_disk``: an
    OSError other than the disk's passes as it is, for a caller with its own handling.
    """
    targets = [writable(t, key, fix) for t in targets]
    temps = [t.with_name(f".{t.name}.{os.getpid()}.tmp") for t in targets]
    try:
        yield temps
        for tmp in temps if fsync else ():
            flush_to_disk(tmp)
        for tmp, target in zip(temps, targets):
            os.replace(tmp, target)
    except OSError as err:
        if err.filename is not None and str(err.filename) not in {str(p) for p in temps + targets}:
            raise  # not ours: an input the block read
        fix = fix or f"choose a {key} path on a writable disk with free space"
        failure = disk_error(err, err.filename or targets[0], key, fix)
        if failure is None and only_disk:
            raise
        raise failure or InputError(err.filename or targets[0], key, f"cannot be written ({err.strerror})",
                                    fix) from None
    finally:
        for tmp in temps:
            tmp.unlink(missing_ok=True)


def write_bytes(path: Path, data, key: str = "output", **options) -> None:
    """``data`` (bytes, a buffer) at ``path``, whole or not at all (``options``: ``replacing``'s)."""
    with replacing(Path(path), key=key, **options) as (tmp,):
        tmp.write_bytes(data)


def flush_to_disk(path: Path) -> None:
    """The file's written data on the disk itself, not only in the OS's page cache."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def publish_dir(tmp: Path, final: Path, whole: Callable[[Path], bool]) -> Path:
    """Rename the finished directory ``tmp`` to ``final``, which is returned. A copy that another
    process (a DDP rank, a sweep job) published first is kept where ``whole`` says it is complete
    (it may be in use) and ``tmp`` removed; an incomplete one is renamed aside first, so that no
    reader sees it half deleted.

    >>> import tempfile
    >>> root = Path(tempfile.mkdtemp())
    >>> for name in ("a", "b"):
    ...     (root / name).mkdir()
    ...     _ = (root / name / "DONE").write_text(name)
    >>> done = lambda d: (d / "DONE").is_file()
    >>> publish_dir(root / "a", root / "entry", done) == root / "entry"
    True
    >>> _ = publish_dir(root / "b", root / "entry", done)  # published already: that copy stays
    >>> (root / "entry" / "DONE").read_text(), sorted(p.name for p in root.iterdir())
    ('a', ['entry'])
    """
    if final.exists():
        if whole(final):
            shutil.rmtree(tmp, ignore_errors=True)
            return final
        trash = final.with_name(f".trash-{final.name}-{os.getpid()}")
        try:
            os.replace(final, trash)
        except OSError:  # another process moved it first
            pass
        shutil.rmtree(trash, ignore_errors=True)
    try:
        os.replace(tmp, final)
    except OSError:  # another process published the same directory first
        shutil.rmtree(tmp, ignore_errors=True)
        if not whole(final):
            raise
    return final
