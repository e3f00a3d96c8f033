"""A multirun's planned jobs and a job's settings, read with Hydra's public override parser."""

from __future__ import annotations

import pytest
from omegaconf import OmegaConf

from pedstate.overrides import parse
from pedstate.reporting.jobs import Job, planned_jobs


def grid_reference(args: list[str]) -> list[list[str]]:
    """The grid sweeper's own expansion (a Hydra internal, used here only to check against)."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper

    return [job for batch in BasicSweeper.split_arguments(parse(args), None) for job in batch]


@pytest.mark.parametrize("params, task", [
    ({"seed": "0,1,2"}, ["model=lstm"]),
    ({"model.hidden_size": "32,64", "optimizer.lr": "0.01,1e+30"}, ["seed=0,1", "+callbacks.x._target_=a.B"]),
    ({"seed": "0,1"}, ["seed=5", "data.subsets={test:[train,val]}", "hydra.sweep.dir=x"]),
    ({}, ["model=gru,lstm", "data.root='/a b'"]),
])  # fmt: skip
def test_planned_jobs_are_the_grid_sweepers(tmp_path, params, task):
    cfg = {"hydra": {"sweeper": {"_target_": "hydra._internal.core_plugins.basic_sweeper.BasicSweeper",
                                 "params": params}, "overrides": {"task": task}}}
    OmegaConf.save(OmegaConf.create(cfg), tmp_path / "multirun.yaml")
    args = [f"{k}={v}" for k, v in params.items()] + task
    assert planned_jobs(tmp_path) == grid_reference(args)


def test_a_sweeper_of_another_kind_plans_nothing(tmp_path):
    OmegaConf.save(OmegaConf.create({"hydra": {"sweeper": {"_target_": "optuna.Sweeper"}}}), tmp_path / "multirun.yaml")
    assert planned_jobs(tmp_path) is None and planned_jobs(tmp_path / "none") is None


def test_a_jobs_settings_are_its_overrides_keys_and_values():
    job = Job("0", ["+callbacks.x._target_=a.B", "model=lstm", "optimizer.lr=0.01", "~logger", "++seed=3"], "completed")
    assert job.settings() == {"callbacks.x._target_": "a.B", "model": "lstm", "optimizer.lr": "0.01", "seed": "3"}
