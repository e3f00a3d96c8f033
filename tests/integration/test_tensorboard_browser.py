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


@pytest.fixture(scope="module")
def logdir(tmp_path_factory):
    """A run (``<logdir>/run``) and a sweep of two jobs (``<logdir>/sweep/{0,1}``), trained side by side."""
    base = tmp_path_factory.mktemp("tensorboard_browser")
    env = cli_env(base / "cache")  # one generated dataset; the cache's writes are atomic
    commands = [[*TINY, f"hydra.run.dir={base}/logs/run"],
                ["-m", *TINY, "trainer.max_epochs=1", "model.hidden_size=16,32", f"hydra.sweep.dir={base}/logs/sweep"]]
    procs = [subprocess.Popen([sys.executable, "-m", "pedstate.train", *c], cwd=ROOT, env=env, text=True,
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE) for c in commands]
    for command, proc in zip(commands, procs):
        _, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, f"pedstate.train {' '.join(command)} failed ({proc.returncode}):\n{err[-4000:]}"
    return base / "logs"


@pytest.fixture(scope="module")
def shown(logdir):
    """The three tabs as the browser shows them, read in one TensorBoard server and one browser."""
    with tensorboard(logdir) as url, headless() as driver:
        return {"time_series": time_series(driver, url, run=RUNS[0]), "custom_scalars": custom_scalars(driver, url),
                "hparams": hparams(driver, url, sessions=len(RUNS))}


def test_time_series_opens_with_train_and_val_on_top(shown):
    groups = shown["time_series"]
    titles = [g["title"] for g in groups]
    assert titles[:2] == ["train", "val"] and "z_results" in titles[2:], titles
    opened = [g["title"] for g in groups if g["open"]]
    assert opened == ["train", "val"], opened  # the one-point results stay folded below the curves
    tags = groups[0]["tags"]
    assert "train/loss" in tags and all(t.startswith("train/") for t in tags), tags


def test_custom_scalars_chart_train_against_val_loss(shown):
    charts = shown["custom_scalars"]["train vs val"]
    assert sorted(charts["loss"]) == sorted(f"{tag} ({run})" for tag in ("train/loss", "val/loss") for run in RUNS)
    assert sorted(charts["balanced accuracy"]) == \
        sorted(f"{tag} ({run})" for tag in ("train/balanced_accuracy", "val/balanced_accuracy") for run in RUNS)


def test_hparams_rows_are_named_by_their_run_and_show_no_hydra_keys(shown):
    table = shown["hparams"]
    assert table["headers"][0] == "Trial ID"
    assert sorted(table["rows"]) == ["run", "sweep/0", "sweep/1"]  # the run directory; a job's <sweep>/<job>
    assert "model.hidden_size=16" in table["rows"]["sweep/0"]["overrides"]
    assert "model.hidden_size=32" in table["rows"]["sweep/1"]["overrides"]
    columns = table["hparams"]  # every hyperparameter the tab can show, beside the headers it shows
    assert "model.hidden_size" in columns and "optimizer.lr" in columns and len(columns) > 20
    for name in [*table["headers"], *columns]:
        assert not any(key in name for key in HYDRA_KEYS) and not name.startswith("paths."), name
