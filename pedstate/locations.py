"""Where pedstate finds its configs, sweeps and shipped model, and where it keeps its caches.

Light on purpose (standard library, platformdirs, and pedstate's own errors and file names):
the compiled kernels ask it for their cache before numba is imported, and every entry point
imports it.

- Configs and sweeps: ``pedstate/conf`` and ``pedstate/sweeps`` inside an installed wheel; in a
  source checkout (editable install, or ``PYTHONPATH``) the ``conf/`` and ``sweeps/`` at the top
  of the repository. ``PEDSTATE_SWEEPS`` points the sweeps elsewhere.
- The shipped model: the files in ``pedstate/pretrained/`` (written by ``python -m
  pedstate.pretrained``), which predict, evaluate, export and ``OnlineEstimator.from_pretrained``
  use when no checkpoint is given.
- Caches: ``PEDSTATE_CACHE`` if set, else the platform's user cache directory
  (``$XDG_CACHE_HOME/pedstate``, by default ``~/.cache/pedstate`` on Linux), whatever the cwd.

Example:
    >>> import os
    >>> (config_dir() / "train.yaml").is_file(), (sweeps_dir() / "sweep").is_dir()
    (True, True)
    >>> cache_dir().is_absolute() or "PEDSTATE_CACHE" in os.environ
    True
    >>> [p.name for p in pretrained_files()]
    ['model.onnx', 'model.json', 'model.npz', 'model.ckpt', 'config.yaml', 'metrics.json']
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

import platformdirs

from pedstate.errors import InputError
from pedstate.rundir import CONFIG, METRICS

PACKAGE = Path(__file__).resolve().parent
PRETRAINED = PACKAGE / "pretrained"
# the export, the weights, and the training run's config and metrics under a run directory's names
PRETRAINED_FILES = ("model.onnx", "model.json", "model.npz", "model.ckpt", CONFIG, METRICS)


def _packaged_or_checkout(name: str) -> Path:
    """``pedstate/<name>`` where a wheel put it, else ``<name>/`` beside the package (a checkout)."""
    packaged = PACKAGE / name
    return packaged if packaged.is_dir() else PACKAGE.parent / name


def config_dir() -> Path:
    """The directory of ``train.yaml`` and the config groups."""
    return _packaged_or_checkout("conf")


def sweeps_dir() -> Path:
    """The directory of the ``sweep`` and ``preset`` groups: ``PEDSTATE_SWEEPS`` if set."""
    return Path(os.environ.get("PEDSTATE_SWEEPS") or _packaged_or_checkout("sweeps"))


def cache_dir() -> Path:
    """Generated data, parsed annotations, features and compiled kernels, shared by every run."""
    return Path(os.environ.get("PEDSTATE_CACHE") or platformdirs.user_cache_dir("pedstate", appauthor=False))


def pretrained_files(directory: Path = PRETRAINED) -> list[Path]:
    """The shipped model's files, in ``PRETRAINED_FILES`` order; an error naming the missing ones
    where the install lacks them."""
    missing = [n for n in PRETRAINED_FILES if not (directory / n).is_file()]
    if missing:
        raise InputError(directory, "shipped model", f"incomplete: {', '.join(missing)} missing",
                         "reinstall pedstate, rebuild it with python -m pedstate.pretrained, or pass ckpt_path=")
    return [directory / n for n in PRETRAINED_FILES]


def pretrained_export() -> Path:
    """model.onnx of the shipped model (model.json and model.npz beside it)."""
    return pretrained_files()[0]


def pretrained_checkpoint() -> Path:
    """model.ckpt of the shipped model."""
    return pretrained_files()[3]


# The kernels read constants from these modules too; numba only checks the kernel's own file
# for changes, so the cache is keyed by all of them (an edited constant is never served stale).
KERNEL_SOURCES = ("online", "features", "tracks/keypoints.py")


def kernel_cache_dir() -> Path | None:
    """Where numba caches the compiled kernels: ``NUMBA_CACHE_DIR`` if set, else
    ``<cache_dir>/numba/<key of the kernel sources>``; None where that cannot be written
    (the kernels are then compiled in every process, as without a cache)."""
    path = Path(os.environ.get("NUMBA_CACHE_DIR") or cache_dir() / "numba" / kernel_sources_key())
    try:
        path.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()  # writable, not only present
    except OSError:
        return None
    return path


def kernel_sources_key() -> str:
    """12 hex digits that change when any file in ``KERNEL_SOURCES`` changes (mtime or size)."""
    files = sorted(f for s in KERNEL_SOURCES for f in ((PACKAGE / s).glob("*.py") if (PACKAGE / s).is_dir()
                                                        else [PACKAGE / s]))
    stamp = "".join(f"{f.relative_to(PACKAGE)}:{f.stat().st_mtime_ns}:{f.stat().st_size};" for f in files)
    return hashlib.sha1(stamp.encode()).hexdigest()[:12]
