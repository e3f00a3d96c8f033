"""A training run whose run directory is on a small disk that fills up: one message, exit code 2,
status.json "failed" with "disk full", no temporary file, and every checkpoint under its final
name whole. The disk is a tmpfs the test mounts (root only: skipped elsewhere)."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest
import torch

from tests.helpers.cli import TINY, run_cli

# A checkpoint of the default network is ~360 kB: two fit (best and last), the third write does not.
SIZE = "900k"


@pytest.fixture
def small_disk(tmp_path) -> Path:
    disk = tmp_path / "disk"
    disk.mkdir()
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={SIZE}", "tmpfs", str(disk)], capture_output=True)
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {proc.stderr.decode()[-200:]}")
    yield disk
    subprocess.run(["umount", str(disk)], check=True)


def test_a_full_disk_stops_training_with_one_line_and_nothing_cut_off(small_disk, tmp_path):
    run = small_disk / "run"
    proc = run_cli("pedstate.train", *TINY, "trainer.max_epochs=4", f"hydra.run.dir={run}", cache=tmp_path / "cache",
                   check=False, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr[-3000:]
    errors = [line for line in proc.stderr.splitlines() if line.startswith("error: ")]
    assert len(errors) == 1 and "disk full" in errors[0], proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr + proc.stdout
    status = json.loads((run / "status.json").read_text())
    assert status["status"] == "failed" and "disk full" in status["error"]
    assert not [p for p in run.rglob("*") if p.name.endswith(".tmp")]
    ckpts = sorted((run / "checkpoints").glob("*.ckpt"))
    assert ckpts, "the first epoch's checkpoints fit on the disk"
    for ckpt in ckpts:  # whole: each loads
        assert "state_dict" in torch.load(ckpt, map_location="cpu", weights_only=True)
