"""`python -m pedstate.evaluate ckpt_path=...` on a training run's checkpoint: the run's own test, again."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.helpers.cli import TINY, run_cli


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> Path:
    base = tmp_path_factory.mktemp("evaluate")
    run_cli("pedstate.train", *TINY, "trainer.max_epochs=1", "plots=true", f"hydra.run.dir={base}/run",
            cache=base / "cache")
    return base


def test_evaluate_cli_reproduces_the_training_test(trained):
    run = trained / "run"
    train_metrics = json.loads((run / "metrics.json").read_text())
    proc = run_cli("pedstate.evaluate", f"ckpt_path={train_metrics['best_checkpoint']}", f"hydra.run.dir={trained}/ev",
                   cache=trained / "cache")
    ev = json.loads((trained / "ev" / "metrics.json").read_text())
    test = {k: v for k, v in train_metrics["test"].items() if k != "loss"}  # evaluate computes no loss
    assert ev["metrics"] == pytest.approx(test, abs=1e-5)  # same frames, same predictions
    assert ev["majority_baseline"] == pytest.approx(train_metrics["majority_baseline"])
    for key in ("confusion_matrix", "ece", "transition_latency_frames", "flicker", "slices"):
        assert key in ev, key
    sliced = train_metrics["evaluation"]["slices"]  # the training run slices its test frames too
    assert {g: sorted(v) for g, v in sliced.items()} == {g: sorted(v) for g, v in ev["slices"].items()}
    for group, slices in ev["slices"].items():
        for name, m in slices.items():
            assert sliced[group][name].pop("undefined", None) == m.pop("undefined", None)
            assert sliced[group][name] == pytest.approx(m, abs=1e-5), (group, name)
    assert sum(map(sum, ev["confusion_matrix"]["counts"])) == ev["metrics"]["frames"]
    assert {Path(p).name for p in ev["plots"]} == {"confusion_matrix.png", "pr_curve.png", "reliability.png",
                                                    "timelines.png", "slices.png"}
    assert all(Path(p).stat().st_size > 10_000 for p in ev["plots"])
    worst = ev["worst_clips"]  # worst_clips=3 by default: contact sheets of the test videos most often wrong
    assert 1 <= len(worst) <= 3 and all(Path(w["files"][0]).is_file() for w in worst)
    assert [w["error"] for w in worst] == sorted((w["error"] for w in worst), reverse=True)
    assert "balanced accuracy" in proc.stderr + proc.stdout


def test_training_run_logs_figures_to_tensorboard(trained):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    run = trained / "run"
    assert (run / "plots" / "timelines.png").is_file()
    tags = set()
    for events in (run / "tensorboard").glob("events.out.tfevents.*"):
        tags |= set(EventAccumulator(str(events)).Reload().Tags()["images"])
    figures = ("confusion_matrix", "pr_curve", "reliability", "timelines", "slices")
    assert {f"z_results/test/{n}" for n in figures} <= tags
    status = json.loads((run / "status.json").read_text())
    assert status["status"] == "completed"


def test_evaluate_cli_makes_its_own_run_directory(trained, tmp_path):
    ckpt = json.loads((trained / "run" / "metrics.json").read_text())["best_checkpoint"]
    run_cli("pedstate.evaluate", f"ckpt_path={ckpt}", "plots=false", cache=trained / "cache", cwd=tmp_path)
    (run,) = (tmp_path / "outputs" / "evaluate" / "runs").iterdir()
    assert ":" not in run.name and json.loads((run / "metrics.json").read_text())["metrics"]["frames"] > 0


def test_calibrate_cli_refits_a_checkpoint_on_its_runs_validation_frames(trained, tmp_path):
    """``python -m pedstate.calibrate`` on a run's best checkpoint (already calibrated by the run):
    the same validation frames give the same temperature, written to ``output``; the source is kept."""
    import torch

    metrics = json.loads((trained / "run" / "metrics.json").read_text())
    ckpt, out = Path(metrics["best_checkpoint"]), tmp_path / "calibrated.ckpt"
    before = ckpt.read_bytes()
    run_cli("pedstate.calibrate", f"ckpt_path={ckpt}", f"output={out}", "drift=false", f"hydra.run.dir={tmp_path}/cal",
            cache=trained / "cache")
    cal = json.loads((tmp_path / "cal" / "metrics.json").read_text())
    assert cal["temperature"] == pytest.approx(metrics["calibration"]["temperature"], rel=1e-3)
    assert cal["frames"] == metrics["calibration"]["frames"] and cal["test"]["frames"] == metrics["test"]["frames"]
    assert cal["nll_after"] <= cal["nll_before"] + 1e-9
    state = torch.load(out, map_location="cpu", weights_only=True)["state_dict"]
    assert float(state["net.temperature"]) == pytest.approx(cal["temperature"])
    assert ckpt.read_bytes() == before
    # drift (the default): the same frames and a reshaped, noisier copy of each, another temperature
    run_cli("pedstate.calibrate", f"ckpt_path={ckpt}", f"output={out}", f"hydra.run.dir={tmp_path}/drift",
            cache=trained / "cache")
    drift = json.loads((tmp_path / "drift" / "metrics.json").read_text())
    assert drift["fitted_on"] == "val+drifted" and drift["frames"] == 2 * cal["frames"]
    assert drift["temperature"] != pytest.approx(cal["temperature"], rel=1e-3)
    assert drift["test"]["frames"] == cal["test"]["frames"] and drift["nll_after"] <= drift["nll_before"] + 1e-9


def test_evaluate_cli_scores_a_subset_with_one_class(trained, tmp_path):
    """Frames of walkers only (as the OpenPose sample's annotated pedestrians): the scores that
    need both classes are listed as undefined, the log says "n/a", and the run completes."""
    from tests.helpers.files import box, write_alphapose, write_tree
    from tests.helpers.tracks import make_track

    walker = make_track(40, walking=True, seed=1)
    boxes = "".join(box(int(f), x=b[0], y=b[1], w=b[2] - b[0], h=b[3] - b[1]) for f, b in zip(walker.frames, walker.boxes))
    root = write_tree(tmp_path / "J", videos=("video_0001",), boxes=boxes,
                      splits={"default": {"train": [], "val": [], "test": ["video_0001"]}})
    (tmp_path / "poses").mkdir()
    write_alphapose(tmp_path / "poses" / "video_0001.json", {0: walker}, with_ids=False)
    run = json.loads((trained / "run" / "metrics.json").read_text())
    proc = run_cli("pedstate.evaluate", f"ckpt_path={run['best_checkpoint']}", "data=jaad", f"data.root={root}",
                   f"data.poses={tmp_path / 'poses'}", "data.require_pose=true", f"hydra.run.dir={tmp_path}/ev",
                   cache=trained / "cache")
    ev = json.loads((tmp_path / "ev" / "metrics.json").read_text())
    assert ev["metrics"]["frames"] == 40 and ev["metrics"]["walking_fraction"] == 1.0
    assert {"balanced_accuracy", "auroc"} <= set(ev["metrics"]["undefined"])
    assert "balanced_accuracy" not in ev["metrics"] and "balanced_accuracy" not in ev["majority_baseline"]
    log = proc.stderr + proc.stdout
    assert "balanced accuracy n/a (majority baseline n/a)" in log and "only one class" in log
