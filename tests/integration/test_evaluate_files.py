"""`python -m pedstate.evaluate input=<pose files> labels=<CSV>`: predict's predictions, scored
the way ../shared/realdev/score.py scores them, per clip group, with plots and TensorBoard."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf
from scipy.stats import rankdata

from pedstate.errors import InputError
from pedstate.evaluation.files import evaluate_files
from tests.helpers.checkpoints import CONFIGS, save_checkpoint
from tests.helpers.cli import run_cli
from tests.helpers.files import people, read_csv, write_alphapose
from tests.helpers.tracks import SHARED, make_track

VIEWS = "group_by='_(c\\d\\d_[a-z_]+)$'"


@pytest.fixture(scope="module")
def ckpt(tmp_path_factory) -> Path:
    return save_checkpoint(tmp_path_factory.mktemp("ckpt") / "last.ckpt", CONFIGS["pose_box"])


def write_labels(path: Path, rows) -> Path:
    with open(path, "w", newline="") as f:
        csv.writer(f).writerows([("clip", "track", "frame", "action"), *rows])
    return path


@pytest.fixture
def labelled(tmp_path) -> tuple[Path, Path]:
    """Three clips (one without track ids) and labels, 8 labelled frames of them never predicted."""
    poses = tmp_path / "poses"
    poses.mkdir()
    write_alphapose(poses / "walk_c00_side.json", people())  # track 3 frames 0-39, track 8 12-24 and 28-39
    write_alphapose(poses / "walk_c02_front.json", {5: make_track(40, walking=True, seed=5)})
    write_alphapose(poses / "still_c02_front.json", {0: make_track(30, walking=False, seed=6)}, with_ids=False)
    rows = [("walk_c00_side", 3, f, "walking") for f in range(40)]
    rows += [("walk_c00_side", 8, f, "standing") for f in range(12, 40)]  # 25-27: no detection
    rows += [("walk_c00_side", 9, f, "walking") for f in range(5)]  # no such track
    rows += [("walk_c02_front", 5, f, "walking") for f in range(10, 40)]  # 0-9 unlabelled
    rows += [("still_c02_front", 0, f, "standing") for f in range(30)]  # the linked track's id
    return poses, write_labels(tmp_path / "labels.csv", rows)


def reference(labels: Path, preds: Path, clips=None, threshold: float = 0.5) -> dict:
    """score.py's definitions written out: missing = wrong, AUROC with p = 0.5 for missing."""
    y = {(r["clip"], r["track"], int(r["frame"])): r["action"] == "walking" for r in csv.DictReader(open(labels))}
    p = {(r["clip"], r["track"], int(r["frame"])): float(r["p_walking"]) for r in csv.DictReader(open(preds))}
    keys = [k for k in sorted(y) if clips is None or k[0] in clips]
    yy = np.array([y[k] for k in keys])
    pp = np.array([p.get(k, 0.5) for k in keys])
    yh = np.where([k in p for k in keys], pp >= threshold, ~yy)
    walk_r, stand_r = (yh & yy).sum() / yy.sum(), (~yh & ~yy).sum() / (~yy).sum()
    ranks = rankdata(pp)
    auroc = (ranks[yy].sum() - yy.sum() * (yy.sum() + 1) / 2) / (yy.sum() * (~yy).sum())
    return {"frames": len(keys), "accuracy": (yh == yy).mean(), "walking_recall": walk_r, "standing_recall": stand_r,
            "balanced_accuracy": (walk_r + stand_r) / 2, "auroc": auroc}


def test_cli_scores_predict_output_with_missing_frames_wrong_by_group_with_plots_and_tensorboard(
        ckpt, labelled, tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    poses, labels = labelled
    common = [f"ckpt_path={ckpt}", f"input={poses}", "backend=numpy"]
    run_cli("pedstate.predict", *common, f"output={tmp_path / 'preds.csv'}", f"hydra.run.dir={tmp_path / 'p'}",
            cache=tmp_path / "cache")
    proc = run_cli("pedstate.evaluate", *common, f"labels={labels}", VIEWS, f"hydra.run.dir={tmp_path / 'ev'}",
                   cache=tmp_path / "cache")
    ev = tmp_path / "ev"
    # the same causal predictions as predict, row for row
    assert read_csv(ev / "predictions.csv") == read_csv(tmp_path / "preds.csv")
    m = json.loads((ev / "metrics.json").read_text())
    assert m["coverage"] | {"fraction": 0} == {"labelled": 133, "predicted": 125, "missing": 8, "missing_walking": 5,
                                                "missing_standing": 3, "fraction": 0}
    ref = reference(labels, tmp_path / "preds.csv")
    assert {k: m["metrics"][k] for k in ref} == pytest.approx(ref, abs=1e-6)
    assert m["metrics_predicted_frames"]["frames"] == 125
    assert list(m["track_start"]) == ["0-9", "10-29", "30+"]  # every predicted labelled frame, by track position
    assert sum(r["frames"] for r in m["track_start"].values()) == 125
    assert sum(map(sum, m["confusion_matrix"]["counts"])) == 133
    rows = m["groups"]["rows"]
    assert sorted(rows) == ["c00_side", "c02_front"] and rows["c02_front"]["clips"] == 2
    assert sum(g["coverage"]["labelled"] for g in rows.values()) == 133
    front = reference(labels, tmp_path / "preds.csv", clips={"walk_c02_front", "still_c02_front"})
    assert {k: rows["c02_front"]["metrics"][k] for k in front} == pytest.approx(front, abs=1e-6)
    assert "| c02_front | 60 | 30 | 30 | 100.0% |" in proc.stderr + proc.stdout  # the table, logged
    assert {Path(p).name for p in m["plots"]} == {"confusion_matrix.png", "pr_curve.png", "reliability.png",
                                                  "timelines.png", "slices.png", "groups.png"}
    tags = {"images": set(), "scalars": set()}
    for events in (ev / "tensorboard").glob("events.out.tfevents.*"):
        found = EventAccumulator(str(events)).Reload().Tags()
        for kind in tags:
            tags[kind] |= set(found[kind])
    assert {"test/groups", "test/confusion_matrix", "test/timelines"} <= tags["images"]
    assert {"test/balanced_accuracy", "test_group/c02_front/balanced_accuracy"} <= tags["scalars"]


def config(ckpt, poses, labels, out, **kw):
    base = OmegaConf.load(Path(__file__).parents[2] / "conf" / "evaluate.yaml")
    for key in ("defaults", "hydra"):
        base.pop(key, None)
    return OmegaConf.merge(base, {"ckpt_path": str(ckpt), "input": str(poses), "labels": str(labels),
                                  "paths": {"output_dir": str(out)}, "backend": "numpy", "plots": False, **kw})


def test_labels_for_unknown_clips_are_named(ckpt, labelled, tmp_path):
    poses, _ = labelled
    labels = write_labels(tmp_path / "l.csv", [("walk_c00_side", 3, 0, "walking"), ("nowhere_c01", 1, 0, "walking")])
    with pytest.raises(InputError, match=r"l.csv: clip: 1 labelled clip\(s\) not in input .*: nowhere_c01"):
        evaluate_files(config(ckpt, poses, labels, tmp_path / "ev"))


def test_bad_label_rows_are_errors_or_counted_skips(ckpt, labelled, tmp_path):
    poses, _ = labelled
    labels = write_labels(tmp_path / "l.csv", [("walk_c00_side", 3, 0, "walking"), ("walk_c00_side", 3, 1, "running"),
                                               ("walk_c00_side", 8, 20, "standing")])
    with pytest.raises(InputError, match="l.csv: line 3: action 'running'"):
        evaluate_files(config(ckpt, poses, labels, tmp_path / "ev", strict=True))
    evaluate_files(config(ckpt, poses, labels, tmp_path / "ev"))
    m = json.loads((tmp_path / "ev" / "metrics.json").read_text())
    assert m["skipped_labels"] == {"bad_label": 1} and m["coverage"]["labelled"] == 2
    bad = tmp_path / "b.csv"
    bad.write_text("clip,frame,action\nx,1,walking\n")
    with pytest.raises(InputError, match="b.csv: header: no column track"):
        evaluate_files(config(ckpt, poses, bad, tmp_path / "ev"))


def test_cli_without_labels_exits_2(ckpt, labelled, tmp_path):
    proc = run_cli("pedstate.evaluate", f"ckpt_path={ckpt}", f"input={labelled[0]}",
                   f"hydra.run.dir={tmp_path / 'ev'}", cache=tmp_path, check=False)
    assert proc.returncode == 2 and "input= needs labels=" in proc.stderr


REALDEV_CLIPS = ("cmu_08_01_c02_front", "cmu_08_01_c00_side_r", "ri_genuine_007_c02_front", "ri_genuine_007_c00_side_r",
                 "cmu_10_04_c02_front")


def test_realdev_numbers_equal_score_py(tmp_path):
    realdev = SHARED / "realdev"
    if not (realdev / "score.py").is_file():
        pytest.skip("../shared/realdev is not present")
    clips = tmp_path / "clips"
    clips.mkdir()
    for name in REALDEV_CLIPS:
        (clips / f"{name}.json").symlink_to(realdev / "clips" / f"{name}.json")
    with open(realdev / "labels.csv") as f:
        rows = [r for r in csv.reader(f)]
    labels = write_labels(tmp_path / "labels.csv", [r for r in rows[1:] if r[0] in REALDEV_CLIPS])
    run_cli("pedstate.evaluate", f"input={clips}", f"labels={labels}", VIEWS, "plots=false",  # the shipped model
            f"hydra.run.dir={tmp_path / 'ev'}", cache=tmp_path / "cache")
    m = json.loads((tmp_path / "ev" / "metrics.json").read_text())
    score = subprocess.run([sys.executable, str(realdev / "score.py"), str(labels), str(tmp_path / "ev" / "predictions.csv")],
                           capture_output=True, text=True, check=True)
    s = json.loads(score.stdout.strip().splitlines()[-1])
    mine = m["metrics"]
    for key in ("accuracy", "balanced_accuracy", "macro_f1", "walking_precision", "walking_recall", "walking_f1",
                "standing_recall", "auroc"):
        assert mine[key] == pytest.approx(s[key], abs=6e-5), key  # score.py rounds to 4 decimals
    assert (m["coverage"]["labelled"], m["coverage"]["fraction"]) == (s["n_labelled"], pytest.approx(s["coverage"]))
    assert m["majority_class"] == s["majority_class"]
    assert m["majority_baseline"]["accuracy"] == pytest.approx(s["majority_accuracy"], abs=6e-5)
    assert sorted(m["groups"]["rows"]) == ["c00_side_r", "c02_front"]


def test_groups_figure_draws_each_group_metric_and_no_bar_where_undefined():
    pytest.importorskip("matplotlib")
    from pedstate.evaluation.plots import groups_figure

    rows = {"c00": {"frames": 10.0, "balanced_accuracy": 0.9, "walking_recall": 0.8, "standing_recall": 1.0, "auroc": 0.95},
            "c01": {"frames": 5.0, "walking_recall": 0.5, "undefined": ["standing_recall"]}}
    heights = [b.get_height() for b in groups_figure(rows, "_(c..)$").axes[0].patches]
    assert heights[0::2] == pytest.approx([0.9, 0.8, 1.0, 0.95])  # bars per metric, one per group
    assert np.isnan(heights[1]) and heights[3] == 0.5 and np.isnan(heights[5]) and np.isnan(heights[7])
