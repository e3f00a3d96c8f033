"""`python -m pedstate.train` end to end: a real Lightning + Hydra run on generated data."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch

from tests.helpers.cli import TINY, run_cli


@pytest.fixture(scope="module")
def cache(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("cache")


def check_run_dir(run: Path) -> dict:
    assert (run / "config.yaml").is_file() and (run / ".hydra" / "config.yaml").is_file()
    ckpts = {p.name for p in (run / "checkpoints").iterdir()}
    assert "last.ckpt" in ckpts and any(n.startswith("best-") for n in ckpts), ckpts
    assert list(run.rglob("events.out.tfevents.*")), "no TensorBoard event file"
    assert ":" not in str(run.relative_to(run.parents[2]))
    metrics = json.loads((run / "metrics.json").read_text())
    assert 0 < metrics["test"]["walking_fraction"] < 1, "tiny test split must hold both classes"
    for key in ("balanced_accuracy", "accuracy", "walking_precision", "walking_recall", "walking_f1", "standing_recall",
                "auroc", "walking_average_precision", "standing_average_precision"):
        assert 0.0 <= metrics["test"][key] <= 1.0, key
    assert metrics["majority_baseline"]["balanced_accuracy"] == 0.5
    assert metrics["best_val"]["balanced_accuracy"] >= metrics["val"]["balanced_accuracy"]  # best >= last
    # best_val is the best checkpoint rescored on val: equal to the score the checkpoint callback kept
    best = torch.load(metrics["best_checkpoint"], weights_only=True)["callbacks"]
    kept = next(v["best_model_score"] for v in best.values() if v.get("monitor") == "val/balanced_accuracy")
    assert metrics["best_val"]["balanced_accuracy"] == pytest.approx(float(kept), abs=1e-5)
    assert 0 <= metrics["best_val"]["standing_recall"] <= 1 and metrics["best_val"]["frames"] > 0
    assert metrics["test"]["frames"] == metrics["majority_baseline"]["frames"] > 0
    last = torch.load(run / "checkpoints" / "last.ckpt", weights_only=True)
    assert last["epoch"] == metrics["epochs"] - 1  # the last epoch's, whether or not it was the best
    return metrics


def test_default_run_writes_everything(cache, tmp_path):
    run = tmp_path / "run"
    proc = run_cli("pedstate.train", *TINY, f"hydra.run.dir={run}", cache=cache)
    metrics = check_run_dir(run)
    assert metrics["epochs"] == 2
    assert "tensorboard --logdir" in proc.stdout + proc.stderr
    ckpt = torch.load(run / "checkpoints" / "last.ckpt", weights_only=True, map_location="cpu")
    assert ckpt["hyper_parameters"]["features"]["groups"] == ["position", "distance", "angle", "angle_dynamic"]


@pytest.mark.parametrize("overrides,expect", [
    (["features=no_angle"], {"features": ["position", "distance"]}),
    (["model=lstm", "optimizer=adamw", "scheduler=cosine"], {"rnn": "lstm"}),
])  # fmt: skip
def test_variants(cache, tmp_path, overrides, expect):
    run = tmp_path / "run"
    run_cli("pedstate.train", *TINY, *overrides, f"hydra.run.dir={run}", cache=cache)
    check_run_dir(run)
    hp = torch.load(run / "checkpoints" / "last.ckpt", weights_only=True)["hyper_parameters"]
    if "features" in expect:
        assert hp["features"]["groups"] == expect["features"]
        assert set(hp["net"]["group_dims"]) == set(expect["features"])
    if "rnn" in expect:
        assert hp["net"]["rnn"] == expect["rnn"]


def test_averaged_weights_are_the_ones_checkpointed_and_tested(cache, tmp_path):
    """callbacks=averaged: the best checkpoint's weights are the moving average, not the last
    update's, and the run's test score is those weights' (re-scored from the checkpoint)."""
    run = tmp_path / "run"
    run_cli("pedstate.train", *TINY, "loader.batch_size=4", "callbacks=averaged", f"hydra.run.dir={run}", cache=cache)
    metrics = check_run_dir(run)
    ckpt = torch.load(metrics["best_checkpoint"], weights_only=True, map_location="cpu")
    avg, current = ckpt["state_dict"], ckpt["current_model_state"]
    assert avg.keys() == current.keys()
    moved = [k for k in avg if avg[k].is_floating_point() and not torch.equal(avg[k], current[k])]
    assert len(moved) > len(avg) // 2, moved
    run_cli("pedstate.evaluate", f"ckpt_path={metrics['best_checkpoint']}", "plots=false",
            f"hydra.run.dir={tmp_path / 'eval'}", cache=cache)
    scored = json.loads((tmp_path / "eval" / "metrics.json").read_text())["metrics"]
    assert scored["balanced_accuracy"] == pytest.approx(metrics["test"]["balanced_accuracy"], abs=1e-5)
    assert scored["auroc"] == pytest.approx(metrics["test"]["auroc"], abs=1e-5)


def test_multirun_jobs_get_distinct_directories(cache, tmp_path):
    sweep = tmp_path / "multi"
    run_cli("pedstate.train", "-m", *TINY, "trainer.max_epochs=1", "seed=0,1", f"hydra.sweep.dir={sweep}", cache=cache)
    jobs = sorted(p for p in sweep.iterdir() if p.is_dir() and p.name.isdigit())
    assert [p.name for p in jobs] == ["0", "1"]
    m0, m1 = (check_run_dir(p) for p in jobs)
    assert m0["run_dir"] != m1["run_dir"]


def test_bad_override_says_what_to_fix(cache, tmp_path):
    proc = run_cli("pedstate.train", *TINY, "features.groups=[position,wings]", f"hydra.run.dir={tmp_path}/r",
                   cache=cache, check=False)
    assert proc.returncode != 0
    assert "wings" in proc.stderr and "choose from" in proc.stderr


def test_init_weights_starts_a_new_run_from_a_checkpoints_network(cache, tmp_path):
    """With no epoch of its own, a run initialised from another run's best checkpoint scores the
    test frames exactly as that run did (refusals: tests/integration/test_bad_config.py)."""
    a, b = tmp_path / "a", tmp_path / "b"
    run_cli("pedstate.train", *TINY, f"hydra.run.dir={a}", cache=cache)
    best = json.loads((a / "metrics.json").read_text())["best_checkpoint"]
    run_cli("pedstate.train", *TINY, f"init_weights={best}", "trainer.max_epochs=0", f"hydra.run.dir={b}", cache=cache)
    assert json.loads((b / "metrics.json").read_text())["test"] == json.loads((a / "metrics.json").read_text())["test"]
