"""Faults: a stopped or killed run resumes to exactly the metrics of the run never stopped.

Every resumed run here is compared, metric by metric, with one uninterrupted run of the same
config (``reference``): stopped cleanly at an epoch boundary, stopped mid-epoch by SIGTERM
(checkpoint at that batch) or by SIGKILL (no checkpoint written: the last epoch's is replayed),
and a SIGTERM sent from outside at an arbitrary moment. Batch size 1 gives ~45 batches an epoch.
"""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

from pedstate.training.lifecycle import read_status
from tests.helpers.cli import ROOT, TINY, cli_env, run_cli

RUN = [*TINY, "data.num_videos=24", "loader.batch_size=1", "trainer.max_epochs=3", "seed=3"]
SIGNAL_AT = ["+callbacks.signal._target_=tests.helpers.interrupt.SignalAt", "+callbacks.signal.epoch=1",
             "+callbacks.signal.batch=20"]
# A resumed run builds only pedstate's own targets from its config.yaml, or those its command line vouches for.
VOUCH = "+callbacks.signal._target_=tests.helpers.interrupt.SignalAt"


@pytest.fixture(scope="module")
def cache(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("cache")


@pytest.fixture(scope="module")
def reference(cache, tmp_path_factory) -> dict:
    """The uninterrupted run's metrics."""
    run = tmp_path_factory.mktemp("reference")
    run_cli("pedstate.train", *RUN, f"hydra.run.dir={run}", cache=cache)
    return metrics(run)


def metrics(run: Path) -> dict:
    return json.loads((run / "metrics.json").read_text())


def scores(m: dict) -> dict:
    """Every number a run measured (test, majority baseline, last and best validation)."""
    return {f"{part}/{k}": v for part in ("test", "majority_baseline", "val", "best_val")
            for k, v in m[part].items() if isinstance(v, (int, float))}


def assert_same_run(resumed: dict, reference: dict) -> None:
    assert resumed["epochs"] == reference["epochs"] == 3
    a, b = scores(resumed), scores(reference)
    assert a.keys() == b.keys() and len(a) > 20
    differ = {k: (a[k], b[k]) for k in a if not math.isclose(a[k], b[k], rel_tol=0, abs_tol=1e-6)}
    assert not differ, f"resumed run differs from the uninterrupted one: {differ}"


def batches_done(last: Path) -> tuple[int, int, bool]:
    """(epoch, batches of it trained, whether that was its last batch) where a checkpoint stands."""
    ckpt = torch.load(last, weights_only=True)
    progress = ckpt["loops"]["fit_loop"]["epoch_loop.batch_progress"]
    return ckpt["epoch"], progress["current"]["completed"], progress["is_last_batch"]


def test_same_seed_same_metrics(cache, reference, tmp_path):
    run_cli("pedstate.train", *RUN, f"hydra.run.dir={tmp_path}", cache=cache)
    assert_same_run(metrics(tmp_path), reference)


def test_stopped_at_an_epoch_boundary_resumes_exactly(cache, reference, tmp_path):
    run_cli("pedstate.train", *RUN, "trainer.max_epochs=1", f"hydra.run.dir={tmp_path}", cache=cache)
    config_before = (tmp_path / "config.yaml").read_text()
    run_cli("pedstate.train", f"resume={tmp_path}", "trainer.max_epochs=3", cache=cache)
    assert_same_run(metrics(tmp_path), reference)
    assert (tmp_path / "config.yaml").read_text() == config_before  # the run's own record stays


def test_sigterm_mid_epoch_checkpoints_that_batch_and_resumes_exactly(cache, reference, tmp_path):
    proc = run_cli("pedstate.train", *RUN, *SIGNAL_AT, f"hydra.run.dir={tmp_path}", cache=cache, check=False)
    assert proc.returncode == 128 + signal.SIGTERM, proc.stderr[-3000:]
    assert f"resume={tmp_path}" in proc.stdout + proc.stderr  # the run says how to continue
    assert batches_done(tmp_path / "checkpoints" / "last.ckpt") == (1, 20, False)
    assert read_status(tmp_path)["status"] == "failed" and not (tmp_path / "metrics.json").exists()
    run_cli("pedstate.train", f"resume={tmp_path}", VOUCH, cache=cache)
    assert_same_run(metrics(tmp_path), reference)
    assert read_status(tmp_path)["status"] == "completed"


def test_sigkill_mid_epoch_is_reported_died_and_resumes_exactly(cache, reference, tmp_path):
    """SIGKILL writes nothing: status.json still says "running", read back as "died"; the resumed
    run replays the killed epoch from the previous epoch's checkpoint."""
    proc = run_cli("pedstate.train", *RUN, *SIGNAL_AT, "+callbacks.signal.sig=SIGKILL", f"hydra.run.dir={tmp_path}",
                   cache=cache, check=False)
    assert proc.returncode == -signal.SIGKILL
    assert json.loads((tmp_path / "status.json").read_text())["status"] == "running"
    status = read_status(tmp_path)
    assert status["status"] == "died" and str(status["pid"]) in status["error"]
    epoch, done, last = batches_done(tmp_path / "checkpoints" / "last.ckpt")
    assert epoch == 0 and last and done > 0  # the end of epoch 0, whatever its number of batches
    resumed = run_cli("pedstate.train", f"resume={tmp_path}", VOUCH, cache=cache)
    assert "ended without recording its end" in resumed.stdout + resumed.stderr  # said, then resumed
    assert_same_run(metrics(tmp_path), reference)


def test_sigterm_from_outside_at_any_moment_resumes_exactly(cache, reference, tmp_path):
    """The signal as a cluster sends it: at whatever batch (or validation) the run is in."""
    args = [sys.executable, "-m", "pedstate.train", *RUN, f"hydra.run.dir={tmp_path}"]
    proc = subprocess.Popen(args, cwd=ROOT, env=cli_env(cache), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)
    last = tmp_path / "checkpoints" / "last.ckpt"
    deadline = time.time() + 240
    while not last.exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    assert last.exists(), "no checkpoint appeared"
    time.sleep(0.3)  # into epoch 1
    proc.send_signal(signal.SIGTERM)
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signal.SIGTERM, out[-3000:]
    assert not (tmp_path / "metrics.json").exists()
    run_cli("pedstate.train", f"resume={tmp_path}", cache=cache)
    assert_same_run(metrics(tmp_path), reference)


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
