"""Sweeps under sweeps/: every job composes (embedded default and data=jaad), and tiny real
multiruns through each launcher installed here survive a failing job and end in one table."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.override_parser.overrides_parser import OverridesParser

from pedstate.data import SyntheticSource
from pedstate.reporting.report import report
from tests.helpers.cli import ROOT, TINY, cli_env, run_cli

GRID = ["ablation", "rnn", "embedding", "schedule"]
DATA = {"default": [], "jaad": ["data=jaad", "data.root=/nonexistent/JAAD"]}  # composing reads no data


@pytest.fixture
def conf(monkeypatch):
    monkeypatch.setenv("PEDSTATE_SWEEPS", str(ROOT / "sweeps"))  # found from any cwd
    monkeypatch.chdir(ROOT.parent)
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        yield lambda *o: compose("train", overrides=list(o), return_hydra_config=True)


def planned(cfg, extra=()) -> list[list[str]]:
    args = [f"{k}={v}" for k, v in cfg.hydra.sweeper.params.items()] + list(extra)
    return BasicSweeper.split_arguments(OverridesParser.create().parse_overrides(args), None)[0]


def values(cfg) -> list[str]:
    """Each value of each swept key once, as an override (seeds aside): all values compose."""
    params = [f"{k}={v}" for k, v in cfg.hydra.sweeper.params.items() if k != "seed"]
    return [f"{o.get_key_element()}={v}" for o in OverridesParser.create().parse_overrides(params)
            for v in o.sweep_string_iterator()]


@pytest.mark.parametrize("sweep", GRID)
def test_every_value_of_every_sweep_composes(conf, sweep):
    cfg = conf(f"sweep={sweep}")
    assert len(planned(cfg)) >= 12 and f"_{sweep}_" in cfg.hydra.sweep.dir
    epochs = 80 if sweep == "ablation" else conf().trainer.max_epochs  # the paper's recipe / the default
    for value in values(cfg):
        assert conf(f"sweep={sweep}", value).trainer.max_epochs == epochs
    # Sweeps set no data keys, so one job per data source shows they work on both.
    for data, extra in DATA.items():
        quick = conf(f"sweep={sweep}", "preset=quick", *extra, values(cfg)[-1])
        assert quick.data._target_.endswith("JaadSource" if data == "jaad" else "SyntheticSource")
        assert quick.trainer.max_epochs == 1 and quick.hydra.sweeper.params.seed == "0,1"


def test_ablation_sweep_is_table_three_with_the_papers_recipe(conf):
    cfg = conf("sweep=ablation")
    jobs = [conf("sweep=ablation", v) for v in values(cfg)]
    assert len({(tuple(c.features.groups), c.features.dynamic) for c in jobs}) == 5  # the 5 feature sets
    assert len(planned(cfg)) == 15  # x 3 seeds
    paper = conf("experiment=paper")
    assert all(c.optimizer.lr == paper.optimizer.lr == 2e-4 and c.scheduler == paper.scheduler for c in jobs)


def test_optuna_search_composes_in_memory(conf):
    cfg = conf("sweep=search")
    assert cfg.hydra.sweeper._target_.endswith("OptunaSweeper") and cfg.hydra.sweeper.storage is None
    assert cfg.hydra.sweeper.direction == "maximize" and "optimizer.lr" in cfg.hydra.sweeper.params


def multirun(tmp_path, *overrides) -> tuple[Path, object]:
    sweep = tmp_path / "multi"
    proc = run_cli("pedstate.train", "-m", *TINY, "trainer.max_epochs=1", "plots=false", *overrides,
                   f"hydra.sweep.dir={sweep}", cache=tmp_path / "cache", check=False, timeout=400)
    return sweep, proc


def read_csv(sweep: Path, name: str = "report.csv") -> dict[str, dict]:
    with (sweep / name).open() as f:
        return {r["configuration"]: r for r in csv.DictReader(f)}


def test_sweeps_are_found_from_any_working_directory(tmp_path):
    env = cli_env(tmp_path / "cache")
    env.pop("PEDSTATE_SWEEPS", None)
    proc = subprocess.run([sys.executable, "-m", "pedstate.train", "sweep=cv", "--cfg", "job"], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "holdout_every: 5" in proc.stdout


def test_basic_launcher_keeps_results_of_a_diverging_job(tmp_path):
    # 2 configs x 2 seeds: a healthy learning rate and one that diverges (its jobs fail after training).
    sweep, proc = multirun(tmp_path, "optimizer=sgd", "optimizer.lr=0.01,1e+30", "seed=0,1")
    assert proc.returncode != 0, "a failed job must make the multirun fail"
    assert sorted(p.name for p in sweep.iterdir() if p.name.isdigit()) == ["0", "1", "2", "3"]
    md = report(sweep, plots=False)
    rows = read_csv(sweep)
    assert [rows[f"optimizer.lr={lr}"]["finished"] for lr in ("0.01", "1e+30")] == ["2", "0"]
    assert rows["optimizer.lr=1e+30"]["failed"] == "2" and rows["optimizer.lr=1e+30"]["accuracy_mean"] == "nan"
    healthy = [d for d in sweep.iterdir() if d.name.isdigit()
               and "optimizer.lr=0.01" in (d / ".hydra" / "overrides.yaml").read_text()]
    jobs = [json.loads((d / "metrics.json").read_text())["test"]["accuracy"] for d in healthy]
    assert len(jobs) == 2
    assert float(rows["optimizer.lr=0.01"]["accuracy_mean"]) == pytest.approx(sum(jobs) / 2, abs=1e-6)
    assert "DivergedError" in md and "| `optimizer.lr=1e+30` | 0 | 2 |" in md
    assert "Shared overrides: `" in md and "optimizer=sgd" in md.split("Shared overrides")[1].split("\n")[0]


@pytest.mark.parametrize("launcher", ["joblib", "submitit_local"])
def test_parallel_launchers_survive_a_bad_override(tmp_path, launcher):
    extra = ["hydra.launcher.n_jobs=2"] if launcher == "joblib" else ["hydra.launcher.timeout_min=5"]
    sweep, proc = multirun(tmp_path, f"hydra/launcher={launcher}", *extra, "model.rnn=gru,bogus", "seed=0,1")
    assert proc.returncode != 0
    md = report(sweep, plots=False)
    rows = read_csv(sweep)
    assert (rows["model.rnn=gru"]["finished"], rows["model.rnn=gru"]["failed"]) == ("2", "0"), md
    assert (rows["model.rnn=bogus"]["finished"], rows["model.rnn=bogus"]["failed"]) == ("0", "2"), md
    assert 0.0 <= float(rows["model.rnn=gru"]["balanced_accuracy_mean"]) <= 1.0
    assert "model.rnn must be 'gru' or 'lstm'" in md


def test_cv_sweep_validates_on_every_training_video_once_and_never_tests(tmp_path):
    sweep, proc = multirun(tmp_path, "sweep=cv", "data.holdout_every=2")
    assert proc.returncode == 0, proc.stderr[-2000:]
    jobs = [json.loads((sweep / k / "metrics.json").read_text()) for k in ("0", "1")]
    assert all("test" not in m and m["best_val"]["frames"] > 0 for m in jobs)
    assert all("test: 0 videos" in (sweep / k / "train.log").read_text() for k in ("0", "1"))  # never loaded
    pooled = SyntheticSource(str(tmp_path / "cache"), num_videos=10,
                             subsets={"train": ["train", "val"]}).load()["train"]
    assert sum(m["best_val"]["frames"] for m in jobs) == sum(int((t.labels >= 0).sum()) for t in pooled)
    md = report(sweep, plots=False)  # nothing was tested: the report scores validation
    assert md.count("Validation metrics of each job's best checkpoint") == 1 and "| `(all jobs)` | 2 | 0 |" in md
    row = next(iter(read_csv(sweep, "report-val.csv").values()))
    mean = sum(m["best_val"]["balanced_accuracy"] for m in jobs) / 2
    assert float(row["balanced_accuracy_mean"]) == pytest.approx(mean, abs=1e-6)
    assert "Validation metrics of each job's last epoch" in report(sweep, plots=False, split="last")
    row = next(iter(read_csv(sweep, "report-last.csv").values()))  # no epoch chosen on the held-out videos
    assert float(row["balanced_accuracy_mean"]) == pytest.approx(sum(m["val"]["balanced_accuracy"] for m in jobs) / 2)
    assert "finished without test metrics (test=false?)" in report(sweep, plots=False, split="test")


def test_optuna_sweeper_runs_in_memory(tmp_path):
    sweep, proc = multirun(tmp_path, "sweep=search", "hydra.sweeper.n_trials=2")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert (sweep / "optimization_results.yaml").is_file()
    md = report(sweep, plots=False)
    assert "Jobs: 2 (2 finished, 0 failed)" in md and "Optuna best trial" in md
