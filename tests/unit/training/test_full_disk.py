"""A full or failing disk: checkpoints and status.json are whole under their names or not there,
no temporary file is left, and the error is one message (a ``DiskError``), exit code 2."""

from __future__ import annotations

import errno
import json
import os
from pathlib import Path

import lightning as L
import pytest
import torch

from pedstate.cli import user_facing
from pedstate.errors import DiskError
from pedstate.rundir import STATUS
from pedstate.training.checkpoint_io import AtomicCheckpointIO
from pedstate.training.lifecycle import recorded, write_status


class Cfg:
    """The one key ``recorded`` reads: the run directory."""

    def __init__(self, out: Path):
        self.paths = type("Paths", (), {"output_dir": str(out)})()


def fsync_fails(monkeypatch, code: int) -> None:
    """The disk fills (or fails) once part of the file is written: at its flush to disk."""
    def fail(fd):
        raise OSError(code, os.strerror(code))

    monkeypatch.setattr(os, "fsync", fail)


def test_a_checkpoint_is_written_whole_and_leaves_no_temporary_file(tmp_path):
    AtomicCheckpointIO().save_checkpoint({"epoch": 3, "w": torch.arange(5.0)}, tmp_path / "ckpts" / "last.ckpt")
    assert sorted(p.name for p in (tmp_path / "ckpts").iterdir()) == ["last.ckpt"]
    assert torch.load(tmp_path / "ckpts" / "last.ckpt", weights_only=True)["epoch"] == 3


@pytest.mark.parametrize("code,what", [(errno.ENOSPC, "disk full"), (errno.EIO, "disk error"),
                                       (errno.EDQUOT, "disk quota exceeded")])
def test_a_full_disk_keeps_the_earlier_checkpoint_whole_and_leaves_no_tmp(tmp_path, monkeypatch, code, what):
    target = tmp_path / "last.ckpt"
    AtomicCheckpointIO().save_checkpoint({"epoch": 1, "w": torch.zeros(3)}, target)
    before = target.read_bytes()
    fsync_fails(monkeypatch, code)
    with pytest.raises(DiskError) as err:
        AtomicCheckpointIO().save_checkpoint({"epoch": 2, "w": torch.ones(10_000)}, target)
    assert err.value.path == str(target) and err.value.entry == "checkpoint" and err.value.problem.startswith(what)
    assert "resume=" in err.value.fix
    assert target.read_bytes() == before and [p.name for p in tmp_path.iterdir()] == ["last.ckpt"]


def test_another_os_error_is_not_called_a_full_disk(tmp_path, monkeypatch):
    fsync_fails(monkeypatch, errno.EACCES)
    with pytest.raises(PermissionError):
        AtomicCheckpointIO().save_checkpoint({"epoch": 2}, tmp_path / "last.ckpt")
    assert list(tmp_path.iterdir()) == []


def test_the_trainer_writes_its_checkpoints_through_it():
    trainer = L.Trainer(accelerator="cpu", logger=False, enable_progress_bar=False, enable_model_summary=False,
                        plugins=[AtomicCheckpointIO()])
    assert isinstance(trainer.strategy.checkpoint_io, AtomicCheckpointIO)


def test_a_run_that_meets_a_full_disk_records_disk_full(tmp_path):
    @recorded
    def task(cfg):
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "tensorboard" / "events"))

    with pytest.raises(DiskError) as err:
        task(Cfg(tmp_path))
    assert "resume=" in err.value.fix
    status = json.loads((tmp_path / STATUS).read_text())
    assert status["status"] == "failed" and "disk full" in status["error"]
    assert sorted(p.name for p in tmp_path.iterdir()) == [STATUS]


def test_status_json_stays_whole_and_leaves_no_tmp_on_a_full_disk(tmp_path, monkeypatch):
    write_status(tmp_path, status="running")
    real = Path.write_text

    def half(self, text, *a, **kw):  # half the text reaches the disk, then it is full
        real(self, text[: len(text) // 2], *a, **kw)
        raise OSError(errno.ENOSPC, "No space left on device", str(self))

    monkeypatch.setattr(Path, "write_text", half)
    with pytest.raises(DiskError):
        write_status(tmp_path, status="failed", error="x")
    monkeypatch.undo()
    assert [p.name for p in tmp_path.iterdir()] == [STATUS]
    assert json.loads((tmp_path / STATUS).read_text())["status"] == "running"


def test_a_run_whose_status_cannot_be_written_still_reports_its_own_error(tmp_path, monkeypatch):
    def full(self, *args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(self))

    @recorded
    def task(cfg):
        monkeypatch.setattr(Path, "write_text", full)
        raise ValueError("the run's own error")

    with pytest.raises(ValueError, match="the run's own error"):
        task(Cfg(tmp_path))


def test_any_command_shows_a_full_disk_as_one_line_and_exit_code_2(capsys):
    with pytest.raises(SystemExit) as stop:
        with user_facing("evaluate"):
            raise OSError(errno.ENOSPC, "No space left on device", "/run/plots/confusion.png")
    assert stop.value.code == 2
    assert capsys.readouterr().err.splitlines() == [
        "error: /run/plots/confusion.png: output: disk full (No space left on device) "
        "(fix: free space on that disk, or write to another one)"]
    with pytest.raises(PermissionError), user_facing("evaluate"):
        raise PermissionError(errno.EACCES, "Permission denied", "/x")
