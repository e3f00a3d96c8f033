"""The jobs of a finished (or interrupted) Hydra multirun, read back from its directory.

A job directory holds ``.hydra/overrides.yaml`` (what Hydra ran), ``status.json`` (how it
ended, pedstate.training.lifecycle) and ``metrics.json`` (what it measured). A job that
stayed "running" was killed ("died" where its process is known to be gone); a job the sweep
planned but never started has no directory (planned jobs are re-derived from
``multirun.yaml`` for Hydra's grid sweeper).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from pathlib import Path

from omegaconf import OmegaConf

from pedstate.errors import InputError
from pedstate.overrides import parse
from pedstate.rundir import RunDir
from pedstate.training.lifecycle import read_status

FINISHED = "completed"
# what a report scores: a job's test metrics, its best checkpoint's on the validation subset, or
# its last epoch's there (no epoch chosen on those frames, so not flattered by that choice)
SPLITS = {"test": "test", "val": "best_val", "last": "val"}
SCORED = {"test": "Test metrics", "val": "Validation metrics of each job's best checkpoint",
          "last": "Validation metrics of each job's last epoch"}


@dataclass
class Job:
    name: str  # the job's directory name (its number)
    overrides: list[str]
    status: str  # completed | failed | died | running | killed or unfinished | not started
    error: str = ""
    metrics: dict = field(default_factory=dict)
    split: str = "test"  # which metrics ``scores`` are (SPLITS)

    @property
    def scores(self) -> dict:
        return self.metrics.get(SPLITS[self.split], {})

    @property
    def finished(self) -> bool:
        return self.status == FINISHED

    def settings(self) -> dict[str, str]:
        return {o.key_or_group: o.get_value_element_as_str() for o in parse(self.overrides)
                if o.value_type is not None}  # a deletion (~key) sets nothing


def _order(name: str):
    return (0, int(name), "") if name.isdigit() else (1, 0, name)


def read_job(job_dir: Path, split: str = "test") -> Job:
    overrides = [str(o) for o in OmegaConf.load(job_dir / ".hydra" / "overrides.yaml")]
    metrics = RunDir(job_dir).read_metrics() or {}
    status = read_status(job_dir) or {}
    state = status.get("status") or (FINISHED if "test" in metrics else "killed or unfinished")
    if state == "running":  # its process lives, or runs on another host, or predates the pid record
        state = "running" if status.get("pid") and status.get("host") else "killed or unfinished"
    if state == FINISHED and not metrics.get(SPLITS[split]):
        why = "test=false?" if split == "test" else "no validation subset?"
        state, status["error"] = "failed", f"finished without {split} metrics ({why})"
    return Job(job_dir.name, overrides, state, status.get("error", ""), metrics, split)


def planned_jobs(sweep_dir: Path) -> list[list[str]] | None:
    """Every job's overrides as Hydra's grid sweeper planned them, or None (other sweepers)."""
    path = sweep_dir / "multirun.yaml"
    if not path.is_file():
        return None
    cfg = OmegaConf.load(path)
    if not str(OmegaConf.select(cfg, "hydra.sweeper._target_", default="")).endswith("BasicSweeper"):
        return None
    params = OmegaConf.select(cfg, "hydra.sweeper.params") or {}
    args = [f"{k}={v}" for k, v in params.items()] + list(OmegaConf.select(cfg, "hydra.overrides.task") or [])
    # as the grid sweeper expands them: per key its last override, each sweep's values, every combination
    choices = {}
    for o in parse(args):
        key = o.get_key_element()
        if not o.is_sweep_override():
            choices[key] = [f"{key}={o.get_value_element_as_str()}"]
        elif o.is_discrete_sweep():
            choices[key] = [f"{key}={v}" for v in o.sweep_string_iterator()]
        else:  # a range or interval: no grid of it
            return None
    return [list(job) for job in itertools.product(*choices.values())]


def collect(sweep_dir: str | Path, split: str = "test") -> list[Job]:
    """All jobs of a multirun directory, in job order, scored on ``split``; raise if it holds none."""
    if split not in SPLITS:
        raise InputError("command line", "--split", f"must be one of {list(SPLITS)}, got {split!r}",
                         "pass --split test, val or last")
    sweep_dir = Path(sweep_dir)
    if not sweep_dir.is_dir():
        raise InputError(sweep_dir, "sweep_dir", "no such directory",
                         "pass a multirun directory, e.g. outputs/train/multiruns/<time>_<sweep>_<pid>")
    jobs = [read_job(d, split) for d in sweep_dir.iterdir()
            if (d / ".hydra" / "overrides.yaml").is_file()]
    planned = planned_jobs(sweep_dir)
    if planned:  # matched by overrides, whatever hydra.sweep.subdir names the directories
        ran = {frozenset(j.overrides) for j in jobs}
        jobs += [Job(str(i), o, "not started") for i, o in enumerate(planned) if frozenset(o) not in ran]
    jobs.sort(key=lambda j: _order(j.name))
    if not jobs:
        raise InputError(sweep_dir, "sweep_dir", "no job directories (with .hydra/overrides.yaml) found",
                         "pass the directory a multirun printed")
    return jobs
