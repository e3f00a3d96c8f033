"""Training settings that reached torch's own traceback: now one message naming the key, exit 2;
a diverged run's checkpoints are moved out of the way, so predict cannot use them by mistake."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.helpers.cli import TINY, run_cli


@pytest.fixture(scope="module")
def cache(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("cache")


@pytest.mark.parametrize("overrides, says", [
    (["optimizer.lr=fast"], "config: optimizer: cannot be built from these settings"),
    (["optimizer.lr=-0.1"], "Invalid learning rate: -0.1"),
    (["loader.batch_size=0"], "loader.batch_size must be a positive integer, got 0"),
    (["loader.max_len=0"], "loader.max_len must be a positive integer, got 0"),
    (["loader.min_len=100"], "loader.min_len (100) must not exceed loader.max_len (64)"),
    (["loader.max_len=50000", "loader.min_len=50000"], "loader.min_len=50000 is above every training track"),
])  # fmt: skip
def test_bad_training_setting_is_one_message(cache, tmp_path, overrides, says):
    proc = run_cli("pedstate.train", *TINY, *overrides, f"hydra.run.dir={tmp_path}/run", cache=cache, check=False)
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert says in proc.stderr and "Traceback" not in proc.stderr


def test_diverged_run_is_one_message_and_leaves_no_checkpoint_to_use(cache, tmp_path):
    run = tmp_path / "run"
    proc = run_cli("pedstate.train", *TINY, "optimizer=sgd", "optimizer.lr=1e+30", f"hydra.run.dir={run}",
                   cache=cache, check=False)
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert "training diverged" in proc.stderr and "checkpoints.diverged" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not (run / "checkpoints").exists() and any((run / "checkpoints.diverged").glob("*.ckpt"))
    status = json.loads((run / "status.json").read_text())
    assert status["status"] == "failed" and "DivergedError" in status["error"]
