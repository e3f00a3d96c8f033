"""A sweep's jobs -> one row per configuration, mean +- std over seeds of each test metric."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pedstate.reporting.jobs import Job

# (key in metrics.json "test", column name)
METRICS = (
    ("balanced_accuracy", "balanced acc."), ("accuracy", "accuracy"), ("walking_precision", "walking precision"),
    ("walking_recall", "walking recall"), ("walking_f1", "walking F1"), ("standing_recall", "standing recall"),
    ("macro_f1", "macro F1"), ("auroc", "AUROC"),
)  # fmt: skip
# The paper's Table III (accuracy on JAAD), in its order.
TABLE_III = {"all": ("all", 0.887), "no_position": ("w/o position", 0.873), "no_distance": ("w/o distance", 0.870),
             "no_angle": ("w/o angle", 0.851), "no_dynamic": ("w/o dynamic", 0.868)}
SEED_KEYS = ("seed", "data.holdout_fold")  # averaged over like seeds: the folds of sweep=cv


@dataclass
class Row:
    settings: dict[str, str]
    jobs: list[Job] = field(default_factory=list)

    @property
    def label(self) -> str:
        return " ".join(f"{k}={v}" for k, v in self.settings.items()) or "(all jobs)"

    @property
    def finished(self) -> list[Job]:
        return [j for j in self.jobs if j.finished]

    @property
    def failed(self) -> int:
        return len(self.jobs) - len(self.finished)

    def values(self, metric: str) -> np.ndarray:
        return np.array([j.scores.get(metric, np.nan) for j in self.finished], np.float64)

    def mean_std(self, metric: str) -> tuple[float, float]:
        """Mean and sample std (n-1) over finished seeds; std NaN below 2 values."""
        v = self.values(metric)
        v = v[np.isfinite(v)]
        if len(v) == 0:
            return float("nan"), float("nan")
        return float(v.mean()), float(v.std(ddof=1)) if len(v) > 1 else float("nan")


def split_settings(jobs: list[Job]) -> tuple[list[str], dict[str, str]]:
    """(keys that differ between jobs, other than the seed; settings shared by all jobs)."""
    all_settings = [j.settings() for j in jobs]
    keys = list(dict.fromkeys(k for s in all_settings for k in s))
    varying = [k for k in keys if k not in SEED_KEYS and len({s.get(k) for s in all_settings}) > 1]
    shared = {k: all_settings[0][k] for k in keys if k not in varying and k not in SEED_KEYS and k in all_settings[0]}
    return varying, shared


def group_rows(jobs: list[Job]) -> tuple[list[Row], dict[str, str]]:
    """One row per configuration (the varying settings, seed excluded), in first-job order."""
    varying, shared = split_settings(jobs)
    rows: dict[tuple, Row] = {}
    for job in jobs:
        s = job.settings()
        key = tuple(s.get(k, "") for k in varying)
        rows.setdefault(key, Row(dict(zip(varying, key)))).jobs.append(job)
    return list(rows.values()), shared


def is_ablation(rows: list[Row]) -> bool:
    """The sweep varies the feature set only, over the paper's ablations."""
    return bool(rows) and all(list(r.settings) == ["features"] and r.settings["features"] in TABLE_III for r in rows)


def ablation_order(rows: list[Row]) -> list[Row]:
    order = list(TABLE_III)
    return sorted(rows, key=lambda r: order.index(r.settings["features"]))


def baseline(jobs: list[Job], metric: str = "accuracy") -> float | None:
    """The majority baseline on the test frames (the same frames for every job of one dataset)."""
    vals = [j.metrics["majority_baseline"][metric] for j in jobs if j.finished and "majority_baseline" in j.metrics]
    return float(np.mean(vals)) if vals else None


def fmt(mean: float, std: float) -> str:
    """Mean ± std to 3 decimals; the mean alone for one seed; a dash for none.

    >>> fmt(0.8871, 0.0123), fmt(0.5, float("nan")), fmt(float("nan"), float("nan"))
    ('0.887 ± 0.012', '0.500', '–')
    """
    if not np.isfinite(mean):
        return "–"
    return f"{mean:.3f}" if not np.isfinite(std) else f"{mean:.3f} ± {std:.3f}"
