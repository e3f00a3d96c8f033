"""A run directory and the files in it: the one place that knows their names.

Training, evaluation, calibration, the shipped model's rebuild and reports all keep their
results in one layout::

    <run>/config.yaml            the composed config (resolved), as the run used it
    <run>/metrics.json           what it measured
    <run>/status.json            how it ended: running / completed / failed (training.lifecycle)
    <run>/checkpoints/           last.ckpt and best-*.ckpt (checkpoints.diverged/ when set aside)
    <run>/predictions.csv        per-frame p_walking, where a command predicts
    <run>/plots/                 figures

Every file is written whole or not at all (``pedstate.atomic.replacing``): a reader never sees
half a metrics.json, and a failed write leaves the previous file as it was.

Example:
    >>> import tempfile
    >>> run = RunDir(tempfile.mkdtemp())
    >>> run.write_metrics({"test": {"balanced_accuracy": 0.9}})
    >>> run.read_metrics()["test"], run.metrics.name, run.last_checkpoint.relative_to(run.path).as_posix()
    ({'balanced_accuracy': 0.9}, 'metrics.json', 'checkpoints/last.ckpt')
    >>> RunDir.of_checkpoint(run.last_checkpoint).path == run.path, run.read_status()
    (True, None)
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from pedstate.atomic import replacing

CONFIG = "config.yaml"
METRICS = "metrics.json"
STATUS = "status.json"
CHECKPOINTS = "checkpoints"
DIVERGED = "checkpoints.diverged"
LAST = "last.ckpt"
PREDICTIONS = "predictions.csv"
PLOTS = "plots"


def write_json(path: Path, data, key: str = "output", fix: str | None = None) -> None:
    """``data`` as indented JSON at ``path``, whole or not at all (``key``, ``fix``: for the
    error where it cannot be written, as ``replacing`` takes them)."""
    write_text(path, json.dumps(data, indent=2), key, fix)


def write_text(path: Path, text: str, key: str = "output", fix: str | None = None) -> None:
    """``text`` at ``path``, whole or not at all."""
    with replacing(Path(path), key=key, fix=fix) as (tmp,):
        tmp.write_text(text)


def read_json(path: Path) -> dict | None:
    """The JSON object at ``path``, None where there is no such file."""
    path = Path(path)
    return json.loads(path.read_text()) if path.is_file() else None


class RunDir:
    """The files of one run directory (see the module), as paths."""

    def __init__(self, path):
        self.path = Path(path)
        self.config, self.metrics, self.status = self.path / CONFIG, self.path / METRICS, self.path / STATUS
        self.checkpoints, self.diverged_checkpoints = self.path / CHECKPOINTS, self.path / DIVERGED
        self.last_checkpoint = self.checkpoints / LAST
        self.predictions, self.plots = self.path / PREDICTIONS, self.path / PLOTS

    @classmethod
    def of_checkpoint(cls, checkpoint) -> RunDir:
        """The run a checkpoint belongs to: ``<run>/checkpoints/<name>.ckpt`` -> ``<run>``."""
        return cls(Path(checkpoint).resolve().parent.parent)

    def best_checkpoints(self) -> list[Path]:
        """``checkpoints/best-*.ckpt``, by name (the epoch is in it)."""
        return sorted(self.checkpoints.glob("best-*.ckpt"))

    def write_config(self, text: str) -> None:
        """config.yaml (YAML text, e.g. ``OmegaConf.to_yaml(cfg, resolve=True)``)."""
        write_text(self.config, text, "config")

    def write_metrics(self, metrics: dict) -> None:
        write_json(self.metrics, metrics, "metrics")

    def write_status(self, status: dict) -> None:
        write_json(self.status, status, "status", "free space on the run directory's disk")

    def read_config(self, own_path_as: str | None = None):
        """config.yaml as data (a DictConfig; nothing in it is built or run: ``run_config`` vets a
        config before its targets are built). ``own_path_as``: the run's own path written so
        (e.g. "<run>"), so that runs written in different places compare equal."""
        from omegaconf import OmegaConf

        text = self.config.read_text()
        return OmegaConf.create(text.replace(str(self.path), own_path_as) if own_path_as else text)

    def read_metrics(self) -> dict | None:
        return read_json(self.metrics)

    def read_status(self) -> dict | None:
        return read_json(self.status)

    def set_checkpoints_aside(self) -> Path | None:
        """Move ``checkpoints/`` to ``checkpoints.diverged/`` (a diverged run's): none is left where
        predict, export, evaluate or resume would be given one. Its new path; None without any."""
        if not self.checkpoints.is_dir():
            return None
        shutil.rmtree(self.diverged_checkpoints, ignore_errors=True)
        self.checkpoints.rename(self.diverged_checkpoints)
        return self.diverged_checkpoints
