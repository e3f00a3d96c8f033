"""The model that ships with pedstate: the default run on the embedded default data.

The files beside this module are written by ``python -m pedstate.pretrained`` (one command, the
same seed, the same files):

  model.onnx, model.json, model.npz   the export (``pedstate.export``): runs without torch
  model.ckpt                          the network's weights and configuration (no optimizer
                                      state), for ``evaluate``, ``export`` and ``init_weights``
  config.yaml                         the training run's composed config
  metrics.json                        its metrics on the generated test videos

``predict``, ``evaluate`` and ``export`` use it when no ``ckpt_path`` is given, and so does
``OnlineEstimator.from_pretrained()``.

Example:
    >>> sorted(p.name for p in files())
    ['config.yaml', 'metrics.json', 'model.ckpt', 'model.json', 'model.npz', 'model.onnx']
"""

from __future__ import annotations

from pathlib import Path

from pedstate.errors import InputError

DIR = Path(__file__).resolve().parent
NAMES = ("model.onnx", "model.json", "model.npz", "model.ckpt", "config.yaml", "metrics.json")


def files(directory: Path = DIR) -> list[Path]:
    """The shipped model's files; an error naming the missing ones where the install lacks them."""
    missing = [n for n in NAMES if not (directory / n).is_file()]
    if missing:
        raise InputError(directory, "shipped model", f"incomplete: {', '.join(missing)} missing",
                         "reinstall pedstate, rebuild it with python -m pedstate.pretrained, or pass ckpt_path=")
    return [directory / n for n in NAMES]


def export_path() -> Path:
    """model.onnx of the shipped model (model.json and model.npz beside it)."""
    return files()[0]


def checkpoint_path() -> Path:
    """model.ckpt of the shipped model."""
    return files()[3]
