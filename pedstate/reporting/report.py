"""One table from a finished multirun (``python -m pedstate.report <multirun dir>``).

Writes report.md, report.csv and plots/ into that directory and prints the Markdown:
one row per configuration (its overrides, seed and CV fold excluded), mean ± std over seeds
and folds of each test metric, finished and failed jobs; for the feature ablation also the
paper's Table III layout with the paper's numbers alongside, and a bar chart. ``--split val``
scores each job's best checkpoint on its validation subset instead: what settings are chosen
on (``sweep=cv`` is cross-validation by video), never the test set. The best of many epochs on
the same frames flatters; ``--split last`` scores each job's last epoch there, no epoch chosen.
"""

from __future__ import annotations

import csv
import importlib.util
import sys
from pathlib import Path

from omegaconf import OmegaConf

from pedstate.atomic import replacing
from pedstate.reporting.aggregate import METRICS, TABLE_III, Row, ablation_order, baseline, fmt, group_rows, is_ablation
from pedstate.reporting.jobs import SCORED, Job, collect
from pedstate.rundir import PLOTS, RunDir, write_text


def data_name(sweep_dir: Path, jobs: list[Job]) -> str:
    for job in jobs:
        run = RunDir(sweep_dir / job.name)
        if run.config.is_file():
            return str(OmegaConf.select(run.read_config(), "data._target_", default="?")).rsplit(".", 1)[-1]
    return "?"


def table(header: list[str], rows: list[list[str]]) -> list[str]:
    line = lambda cells: "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"  # noqa: E731
    return [line(header), "|" + "|".join("---" for _ in header) + "|", *map(line, rows)]


def spread(rows: list[Row]) -> str:
    """What a table cell holds: a sample std needs two jobs, so rows of one job show their value alone.

    >>> from types import SimpleNamespace as R
    >>> spread([R(finished=[1])]), spread([R(finished=[1, 2]), R(finished=[3])])
    ('one finished job per row: its value, no spread', 'mean ± sample std over seeds and folds (n = finished jobs of the row; one job: its value alone)')
    """
    if all(len(r.finished) <= 1 for r in rows):
        return "one finished job per row: its value, no spread"
    one = any(len(r.finished) == 1 for r in rows)
    return ("mean ± sample std over seeds and folds (n = finished jobs of the row"
            + ("; one job: its value alone)" if one else ")"))


def markdown(sweep_dir: Path, jobs: list[Job], rows: list[Row], shared: dict, plots: list[str],
             split: str = "test") -> str:
    done = sum(j.finished for j in jobs)
    data = data_name(sweep_dir, jobs)
    scored = SCORED[split]
    lines = [f"# Sweep report: {sweep_dir.name}", "",
             f"Data: {data}. Jobs: {len(jobs)} ({done} finished, {len(jobs) - done} failed)."
             + (f" Shared overrides: `{' '.join(f'{k}={v}' for k, v in shared.items())}`." if shared else ""),
             f"{scored}, {spread(rows)} (walking = positive class).", ""]
    lines += table(["configuration", "finished", "failed", *(name for _, name in METRICS)],
                   [[f"`{r.label}`", str(len(r.finished)), str(r.failed), *(fmt(*r.mean_std(m)) for m, _ in METRICS)]
                    for r in rows])
    base, base_bal = baseline(jobs), baseline(jobs, "balanced_accuracy")
    if base is not None and split == "test":
        lines += ["", f"Majority baseline (always the training majority) on the same test frames: "
                      f"accuracy {base:.3f}, balanced accuracy {base_bal:.3f}."]
    if is_ablation(rows) and split == "test":
        lines += ["", "## Table III: feature ablation (accuracy)", "",
                  *table(["features", "paper (JAAD)", f"this sweep ({data})", "balanced acc. (this sweep)", "seeds"],
                         [[TABLE_III[r.settings["features"]][0], f"{TABLE_III[r.settings['features']][1]:.3f}",
                           fmt(*r.mean_std("accuracy")), fmt(*r.mean_std("balanced_accuracy")), str(len(r.finished))]
                          for r in ablation_order(rows)])]
        if data != "JaadSource":
            lines += ["", "The paper's numbers are on JAAD; on other data they are a reference only."]
    best = sweep_dir / "optimization_results.yaml"
    if best.is_file():  # written by the Optuna sweeper
        res = OmegaConf.load(best)
        params = " ".join(f"{k}={v}" for k, v in (res.get("best_params") or {}).items())
        lines += ["", f"Optuna best trial: objective {res.get('best_value')} with `{params}`"]
    bad = [j for j in jobs if not j.finished]
    if bad:
        lines += ["", "## Failed jobs", "",
                  *table(["job", "overrides", "status", "error"],
                         [[j.name, f"`{' '.join(j.overrides)}`", j.status, " ".join(j.error.split())[:240]]
                          for j in bad])]
    if plots:
        lines += ["", "Plots: " + ", ".join(f"[{Path(p).name}]({Path(p).relative_to(sweep_dir)})" for p in plots)]
    lines += job_figures(sweep_dir, jobs)
    return "\n".join(lines) + "\n"


FIGURES = ("confusion_matrix", "pr_curve", "reliability", "timelines", "slices")


def job_figures(sweep_dir: Path, jobs: list[Job]) -> list[str]:
    """Each job's own evaluation figures (``plots/`` of its run directory), linked per job; the
    same figures TensorBoard shows for it under ``tensorboard --logdir <sweep dir>``."""
    rows = []
    for job in jobs:
        found = [f for f in FIGURES if (RunDir(sweep_dir / job.name).plots / f"{f}.png").is_file()]
        if found:
            rows.append([job.name, f"`{' '.join(job.overrides)}`",
                         ", ".join(f"[{f.replace('_', ' ')}]({job.name}/{PLOTS}/{f}.png)" for f in found)])
    if not rows:
        return []
    return ["", "## Figures per job", "", "Every job in TensorBoard's HPARAMS tab: "
            f"`tensorboard --logdir {sweep_dir}`.", "", *table(["job", "overrides", "figures"], rows)]


def write_csv(path: Path, rows: list[Row]) -> None:
    keys = list(dict.fromkeys(k for r in rows for k in r.settings))
    with replacing(path, key="report") as (tmp,), tmp.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["configuration", *keys, "finished", "failed",
                    *(f"{m}_{s}" for m, _ in METRICS for s in ("mean", "std"))])
        for r in rows:
            w.writerow([r.label, *(r.settings.get(k, "") for k in keys), len(r.finished), r.failed,
                        *(f"{v:.6f}" for m, _ in METRICS for v in r.mean_std(m))])


def bar_charts(sweep_dir: Path, jobs: list[Job], rows: list[Row], split: str = "test") -> list[str]:
    if importlib.util.find_spec("matplotlib") is None or not any(r.finished for r in rows):
        return []
    from pedstate.evaluation.plots import bars_figure, save

    if split != "test":
        bars = [bar_row(r, "balanced_accuracy", short_label(r)) for r in rows]
        title = f"{sweep_dir.name} (validation, {'best' if split == 'val' else 'last'} epoch)"
        fig = bars_figure(bars, "balanced_accuracy", title, 0.5, "chance / majority")
        return [str(save(fig, sweep_dir / "plots" / f"balanced_accuracy_{split}.png"))]
    if is_ablation(rows):
        ordered = ablation_order(rows)
        bars = [bar_row(r, "accuracy", *TABLE_III[r.settings["features"]]) for r in ordered]
        fig = bars_figure(bars, "accuracy", "Feature ablation (Table III)", baseline(jobs),
                          "majority class, this sweep's test frames")
        return [str(save(fig, sweep_dir / "plots" / "ablation.png"))]
    bars = [bar_row(r, "balanced_accuracy", short_label(r)) for r in rows]
    fig = bars_figure(bars, "balanced_accuracy", sweep_dir.name, 0.5, "chance / majority")
    return [str(save(fig, sweep_dir / "plots" / "balanced_accuracy.png"))]


def short_label(row: Row) -> str:
    """One line per setting, last key part only, numbers to 3 digits: fits under a bar.

    >>> short_label(Row({"optimizer.lr": "0.00125206", "model": "lstm"}))
    'lr=0.00125\\nmodel=lstm'
    """
    def short(v: str) -> str:
        try:
            return f"{float(v):.3g}" if not v.isdigit() else v
        except ValueError:
            return v

    return "\n".join(f"{k.rsplit('.', 1)[-1]}={short(v)}" for k, v in row.settings.items()) or "all jobs"


def bar_row(row: Row, metric: str, name: str, paper: float | None = None) -> dict:
    mean, std = row.mean_std(metric)
    return {"name": name, "mean": mean, "std": std, "paper": paper, "n": len(row.finished)}


def scored_jobs(sweep_dir: str | Path, split: str | None = None) -> tuple[str, list[Job]]:
    """The split and the jobs scored on it; None: test, unless no job was tested and some were
    validated (``sweep=cv``)."""
    jobs = collect(sweep_dir, split or "test")
    if split is None and not any(j.scores for j in jobs) and any(j.metrics.get("best_val") for j in jobs):
        return "val", collect(sweep_dir, "val")
    return split or "test", jobs


def file_name(split: str) -> str:
    return "report" if split == "test" else f"report-{split}"


def report(sweep_dir: str | Path, plots: bool = True, split: str | None = None) -> str:
    """Write report.md / report.csv (other splits: report-<split>.md / .csv) and return the Markdown."""
    sweep_dir = Path(sweep_dir)
    split, jobs = scored_jobs(sweep_dir, split)
    rows, shared = group_rows(jobs)
    pngs = bar_charts(sweep_dir, jobs, rows, split) if plots else []
    md = markdown(sweep_dir, jobs, rows, shared, pngs, split)
    write_text(sweep_dir / f"{file_name(split)}.md", md, "report")
    write_csv(sweep_dir / f"{file_name(split)}.csv", rows)
    print(f"written: {sweep_dir / file_name(split)}.md, .csv", file=sys.stderr)
    return md
