"""Faults: a killed run resumes where it stood, and the same seed gives the same metrics."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

from tests.cli import ROOT, TINY, cli_env, run_cli


@pytest.fixture(scope="module")
def cache(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("cache")


def metrics(run: Path) -> dict:
    return json.loads((run / "metrics.json").read_text())


def test_same_seed_same_metrics_and_resume_continues_exactly(cache, tmp_path):
    """Two uninterrupted runs of one config and seed agree, and so does a run stopped after one
    epoch and resumed: epoch, optimizer, scheduler and RNG state all carry over."""
    a, b, split = tmp_path / "a", tmp_path / "b", tmp_path / "split"
    for run in (a, b):
        run_cli("pedstate.train", *TINY, "trainer.max_epochs=3", "seed=3", f"hydra.run.dir={run}", cache=cache)
    run_cli("pedstate.train", *TINY, "trainer.max_epochs=1", "seed=3", f"hydra.run.dir={split}", cache=cache)
    config_before = (split / "config.yaml").read_text()
    run_cli("pedstate.train", f"resume={split}", "trainer.max_epochs=3", cache=cache)
    assert metrics(a)["test"] == metrics(b)["test"]
    assert metrics(split)["epochs"] == 3
    assert metrics(split)["test"] == pytest.approx(metrics(a)["test"], abs=1e-6)
    assert (split / "config.yaml").read_text() == config_before  # the run's own record stays


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_killed_run_resumes(cache, tmp_path, sig):
    run = tmp_path / "run"
    env = cli_env(cache)
    args = [sys.executable, "-m", "pedstate.train", *TINY, "trainer.max_epochs=200", f"hydra.run.dir={run}"]
    proc = subprocess.Popen(args, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    last = run / "checkpoints" / "last.ckpt"
    deadline = time.time() + 120
    while not last.exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.2)
    assert last.exists(), "no checkpoint appeared"
    time.sleep(1.0)  # well into a later epoch
    proc.send_signal(sig)
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode != 0
    if sig == signal.SIGTERM:
        assert f"resume={run}" in out  # the run says how to continue
    assert not (run / "metrics.json").exists()
    stopped_at = torch.load(last, weights_only=True)["epoch"]
    run_cli("pedstate.train", f"resume={run}", f"trainer.max_epochs={stopped_at + 2}", cache=cache)
    m = metrics(run)
    assert m["epochs"] == stopped_at + 2 and m["test"]["frames"] > 0


def test_resume_of_a_non_run_says_so(cache, tmp_path):
    proc = run_cli("pedstate.train", f"resume={tmp_path}", cache=cache, check=False)
    assert proc.returncode == 2
    assert "not a pedstate run directory" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_simultaneous_runs_keep_apart_and_write_nowhere_else(cache, tmp_path):
    """Two runs started in the same second, from one directory: two run directories, and
    nothing written beside outputs/ (the cache lives where PEDSTATE_CACHE says)."""
    args = [sys.executable, "-m", "pedstate.train", *TINY, "trainer.max_epochs=1"]
    procs = [subprocess.Popen(args, cwd=tmp_path, env=cli_env(cache), stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE, text=True) for _ in range(2)]
    for p in procs:
        assert p.wait(timeout=300) == 0, p.stderr.read()[-3000:]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["outputs"]
    runs = sorted((tmp_path / "outputs" / "train" / "runs").iterdir())
    assert len(runs) == 2
    for run in runs:
        assert metrics(run)["run_dir"] == str(run.resolve()) or metrics(run)["run_dir"].endswith(run.name)
