"""`python -m pedstate.report`: hand-built multirun directories -> the table, against numpy."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from pedstate.report import main
from pedstate.reporting.aggregate import METRICS, TABLE_III
from pedstate.reporting.report import report


def make_job(sweep: Path, num: int, overrides: list[str], status: str = "completed", acc: float | None = None,
             error: str = "") -> None:
    d = sweep / str(num)
    (d / ".hydra").mkdir(parents=True)
    OmegaConf.save(OmegaConf.create(overrides), d / ".hydra" / "overrides.yaml")
    (d / "config.yaml").write_text("data:\n  _target_: pedstate.data.SyntheticSource\n")
    (d / "status.json").write_text(json.dumps({"status": status, "error": error}))
    if acc is not None:
        test = {m: acc for m, _ in METRICS} | {"balanced_accuracy": acc - 0.01}
        (d / "metrics.json").write_text(json.dumps({"test": test, "majority_baseline": {"accuracy": 0.868,
                                                                                         "balanced_accuracy": 0.5}}))


def write_multirun(sweep: Path, params: dict, task: list[str]) -> None:
    OmegaConf.save(OmegaConf.create({"hydra": {
        "sweeper": {"_target_": "hydra._internal.core_plugins.basic_sweeper.BasicSweeper", "params": params},
        "overrides": {"task": task}}}), sweep / "multirun.yaml")


@pytest.fixture
def ablation(tmp_path) -> tuple[Path, dict]:
    """5 feature sets x 3 seeds, planned by multirun.yaml; one job failed, one killed, two never ran."""
    sweep = tmp_path / "sweep"
    sweep.mkdir()
    feats = ["all", "no_position", "no_distance", "no_angle", "no_dynamic"]
    write_multirun(sweep, {"features": ",".join(feats), "seed": "0,1,2"}, ["sweep=ablation", "preset=quick"])
    rng = np.random.default_rng(0)
    accs: dict[str, list[float]] = {f: [] for f in feats}
    for num, (f, seed) in enumerate((f, s) for f in feats for s in range(3)):
        overrides = [f"features={f}", f"seed={seed}", "sweep=ablation", "preset=quick"]
        if num == 4:
            make_job(sweep, num, overrides, "failed", error="DivergedError: training diverged: val/loss is nan")
        elif num == 7:
            make_job(sweep, num, overrides, "running")  # killed: no metrics, status never updated
        elif num in (13, 14):
            continue  # the sweep stopped before these started
        else:
            accs[f].append(float(rng.uniform(0.7, 0.9)))
            make_job(sweep, num, overrides, acc=accs[f][-1])
    return sweep, accs


def test_ablation_report_matches_numpy_and_table_three(ablation):
    sweep, accs = ablation
    md = report(sweep)
    with (sweep / "report.csv").open() as f:
        rows = {r["features"]: r for r in csv.DictReader(f)}
    assert list(rows) == ["all", "no_position", "no_distance", "no_angle", "no_dynamic"]
    for f, vals in accs.items():
        assert float(rows[f]["accuracy_mean"]) == pytest.approx(np.mean(vals), abs=1e-6)
        std = np.std(vals, ddof=1) if len(vals) > 1 else np.nan  # one seed: no spread to report
        assert float(rows[f]["accuracy_std"]) == pytest.approx(std, abs=1e-6, nan_ok=True)
        assert int(rows[f]["finished"]) == len(vals) and int(rows[f]["finished"]) + int(rows[f]["failed"]) == 3
    assert [rows[f]["failed"] for f in ("no_position", "no_distance", "no_dynamic")] == ["1", "1", "2"]
    table3 = md.split("## Table III")[1].split("##")[0]
    names = [line.split("|")[1].strip() for line in table3.splitlines() if line.startswith("| ") and "---" not in line]
    assert names == ["features"] + [TABLE_III[f][0] for f in accs]  # the paper's rows, in its order
    assert "| w/o angle | 0.851 | " in table3
    m, s = np.mean(accs["all"]), np.std(accs["all"], ddof=1)
    assert f"| all | 0.887 | {m:.3f} ± {s:.3f} |" in table3
    assert "Jobs: 15 (11 finished, 4 failed)" in md
    failed = md.split("## Failed jobs")[1]
    assert "DivergedError" in failed and "killed or unfinished" in failed and failed.count("not started") == 2
    assert "Shared overrides: `sweep=ablation preset=quick`" in md
    assert (sweep / "plots" / "ablation.png").stat().st_size > 10_000


def test_generic_sweep_groups_by_all_varying_keys(tmp_path):
    sweep = tmp_path / "s"
    sweep.mkdir()
    num = 0
    for rnn in ("gru", "lstm"):
        for h in ("32", "64"):
            make_job(sweep, num, [f"model={rnn}", f"model.hidden_size={h}", "seed=0"], acc=0.5 + num / 10)
            num += 1
    md = report(sweep, plots=False)
    assert "Table III" not in md and "Failed jobs" not in md
    assert "| `model=lstm model.hidden_size=32` | 1 | 0 | 0.690 | 0.700 |" in md  # one seed: no ± std
    assert not (sweep / "plots").exists()


def test_cli_prints_the_table_and_rejects_a_wrong_directory(ablation, tmp_path, capsys):
    sweep, _ = ablation
    assert main([str(sweep), "--no-plots"]) == 0
    assert "## Table III" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exit_:
        main([str(tmp_path / "nowhere")])
    assert exit_.value.code == 2 and "no such directory" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    with pytest.raises(SystemExit) as exit_:
        main([str(tmp_path / "empty")])
    assert exit_.value.code == 2 and "no job directories" in capsys.readouterr().err


def test_report_links_each_jobs_figures(tmp_path):
    sweep = tmp_path / "s"
    sweep.mkdir()
    for num, h in enumerate(("32", "64")):
        make_job(sweep, num, [f"model.hidden_size={h}"], acc=0.8)
    plots = sweep / "0" / "plots"
    plots.mkdir()
    for name in ("pr_curve", "reliability"):
        (plots / f"{name}.png").write_bytes(b"png")
    md = report(sweep, plots=False)
    figures = md.split("## Figures per job")[1]
    assert "[pr curve](0/plots/pr_curve.png)" in figures and "[reliability](0/plots/reliability.png)" in figures
    assert "| 1 |" not in figures  # job 1 drew none
    assert f"tensorboard --logdir {sweep}" in figures
