"""What TensorBoard shows in a real browser: a tiny training run and a tiny two-job sweep, served
by ``tensorboard --logdir`` and read from headless Chromium's DOM (tests/helpers/tensorboard_ui.py).

tests/integration/test_tensorboard.py checks the same logs with TensorBoard's readers; this checks
what its frontend makes of them: the tag groups' order and which open, the custom-scalars chart,
the HPARAMS rows' names and columns."""

from __future__ import annotations

import subprocess
import sys

import pytest

from tests.helpers.browser import headless, missing
from tests.helpers.cli import ROOT, TINY, cli_env

if reason := missing():
    pytest.skip(f"no headless browser: {reason}", allow_module_level=True)

from tests.helpers.tensorboard_ui import custom_scalars, hparams, tensorboard, time_series  # noqa: E402

RUNS = ["run/tensorboard", "sweep/0/tensorboard", "sweep/1/tensorboard"]  # TensorBoard's run names
HYDRA_KEYS = ("_target_", "_partial_", "_convert_")


def train_run_and_sweep(base):
    """A run (``<base>/logs/run``) and a sweep of two jobs (``<base>/logs/sweep/{0,1}``), trained
    side by side; returns the log directory."""
    env = cli_env(base / "cache")  # one generated dataset; the cache's writes are atomic
    commands = [[*TINY, f"hydra.run.dir={base}/logs/run"],
                ["-m", *TINY, "trainer.max_epochs=1", "model.hidden_size=16,32", f"hydra.sweep.dir={base}/logs/sweep"]]
    procs = [subprocess.Popen([sys.executable, "-m", "pedstate.train", *c], cwd=ROOT, env=env, text=True,
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE) for c in commands]
    for command, proc in zip(commands, procs):
        _, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, f"pedstate.train {' '.join(command)} failed ({proc.returncode}):\n{err[-4000:]}"
    return base / "logs"


def check_time_series(groups):
    """TIME SERIES opens with train/ and val/ on top."""
    titles = [g["title"] for g in groups]
    assert titles[:2] == ["train", "val"] and "z_results" in titles[2:], titles
    opened = [g["title"] for g in groups if g["open"]]
    assert opened == ["train", "val"], opened  # the one-point results stay folded below the curves
    tags = groups[0]["tags"]
    assert "train/loss" in tags and all(t.startswith("train/") for t in tags), tags


def check_custom_scalars(categories):
    """CUSTOM SCALARS charts train against val loss."""
    charts = categories["train vs val"]
    assert sorted(charts["loss"]) == sorted(f"{tag} ({run})" for tag in ("train/loss", "val/loss") for run in RUNS)
    assert sorted(charts["balanced accuracy"]) == \
        sorted(f"{tag} ({run})" for tag in ("train/balanced_accuracy", "val/balanced_accuracy") for run in RUNS)


def check_hparams(table):
    """HPARAMS rows are named by their run and show no Hydra keys."""
    assert table["headers"][0] == "Trial ID"
    assert sorted(table["rows"]) == ["run", "sweep/0", "sweep/1"]  # the run directory; a job's <sweep>/<job>
    assert "model.hidden_size=16" in table["rows"]["sweep/0"]["overrides"]
    assert "model.hidden_size=32" in table["rows"]["sweep/1"]["overrides"]
    # TensorBoard's own order: five hyperparameters, the differing ones (the command line's) by
    # name, then five metrics in the run's order, the best checkpoint's validation figures first
    shown_hparams, shown_metrics = table["headers"][2:7], table["headers"][7:]
    assert "overrides" in shown_hparams and shown_hparams == sorted(shown_hparams), shown_hparams
    assert shown_metrics[0] == "best_val/balanced_accuracy" and len(shown_metrics) == 5, shown_metrics
    columns = table["hparams"]  # every hyperparameter the tab can show, beside the headers it shows
    assert "model.hidden_size" in columns and "optimizer.lr" in columns and len(columns) > 20
    for name in [*table["headers"], *columns]:
        assert not any(key in name for key in HYDRA_KEYS) and not name.startswith("paths."), name


def test_tensorboard_in_a_browser(tmp_path):
    """The three tabs of one run and one sweep, in one server and one browser: one test, as
    pytest-xdist would train a module fixture's logs again in each worker given one of its tests."""
    logdir = train_run_and_sweep(tmp_path)
    with tensorboard(logdir) as url, headless() as driver:
        check_time_series(time_series(driver, url, run=RUNS[0]))
        check_custom_scalars(custom_scalars(driver, url))
        check_hparams(hparams(driver, url, sessions=len(RUNS)))
