"""The robustness report through predict's own path: a perturbation of size none gives the very
same predictions, every perturbation reaches the predictions, and the report's outputs
(metrics.json "robustness", robustness.md, the heatmap, TensorBoard)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from pedstate.errors import InputError
from pedstate.evaluation.files import evaluate_files
from pedstate.evaluation.robustness import perturber
from pedstate.prediction.inputs import find_clips
from pedstate.prediction.settings import PredictSettings
from pedstate.prediction.stream import predict_clips
from pedstate.tracks.perturb import PERTURBATIONS
from tests.helpers.checkpoints import CONFIGS, save_checkpoint
from tests.helpers.files import people, write_alphapose
from tests.helpers.tracks import make_track

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def ckpt(tmp_path_factory) -> Path:
    return save_checkpoint(tmp_path_factory.mktemp("ckpt") / "last.ckpt", CONFIGS["pose_box"])


@pytest.fixture(scope="module")
def clips(tmp_path_factory) -> tuple[Path, Path]:
    """Two clips with track ids and one without (linked), 100 % labelled."""
    root = tmp_path_factory.mktemp("robust")
    poses = root / "poses"
    poses.mkdir()
    write_alphapose(poses / "walk_c00_side.json", people())
    write_alphapose(poses / "walk_c02_front.json", {5: make_track(60, walking=True, seed=5)})
    write_alphapose(poses / "still_c02_front.json", {0: make_track(60, walking=False, seed=6)}, with_ids=False)
    rows = [("walk_c00_side", 3, f, "walking") for f in range(40)]
    rows += [("walk_c00_side", 8, f, "standing") for f in [*range(12, 25), *range(28, 40)]]
    rows += [("walk_c02_front", 5, f, "walking") for f in range(60)]
    rows += [("still_c02_front", 0, f, "standing") for f in range(60)]
    labels = root / "labels.csv"
    with open(labels, "w", newline="") as f:
        csv.writer(f).writerows([("clip", "track", "frame", "action"), *rows])
    return poses, labels


def config(ckpt, poses, labels, out, **kw):
    base = OmegaConf.load(ROOT / "conf" / "evaluate.yaml")
    for key in ("defaults", "hydra"):
        base.pop(key, None)
    return OmegaConf.merge(base, {"ckpt_path": str(ckpt), "input": str(poses), "labels": str(labels),
                                  "paths": {"output_dir": str(out)}, "backend": "numpy", "plots": False, **kw})


def predictions(cfg, perturbation=None) -> dict:
    settings = PredictSettings.of(cfg)
    edit = None if perturbation is None else perturber(perturbation, settings, cfg.perturb_seed, cfg.source_fps)
    found = predict_clips(find_clips(Path(cfg.input)), settings, edit)
    return {(pred.clip, t.track_id): (t.frames.tobytes(), p.tobytes()) for pred in found
            for t, p in zip(pred.tracks, pred.p_walking)}


@pytest.fixture(scope="module")
def unperturbed(ckpt, clips, tmp_path_factory):
    cfg = config(ckpt, *clips, tmp_path_factory.mktemp("ev"))
    return cfg, predictions(cfg)


@pytest.mark.parametrize("name", list(PERTURBATIONS))
def test_a_perturbation_of_size_none_gives_byte_identical_predictions(unperturbed, name):
    cfg, before = unperturbed
    assert predictions(cfg, PERTURBATIONS[name].zero()) == before


@pytest.mark.parametrize("name", list(PERTURBATIONS))
def test_every_perturbation_reaches_the_predictions(unperturbed, name):
    cfg, before = unperturbed
    after = predictions(cfg, PERTURBATIONS[name])
    assert sorted(after) == sorted(before)  # the same people, ids kept
    assert after != before


def test_the_report_scores_each_perturbation_by_group_with_drops_table_heatmap_and_tensorboard(ckpt, clips, tmp_path):
    pytest.importorskip("matplotlib")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    out = tmp_path / "ev"
    chosen = ["hip_narrow", "fps_15", "mirrored"]
    evaluate_files(config(ckpt, *clips, out, perturb=chosen, plots=True, group_by=r"_(c\d\d_[a-z]+)$"))
    m = json.loads((out / "metrics.json").read_text())
    r = m["robustness"]
    assert list(r["perturbations"]) == chosen
    groups = ["overall", "c00_side", "c02_front"]
    assert list(r["unperturbed"]) == groups
    assert r["unperturbed"]["overall"]["balanced_accuracy"] == pytest.approx(m["metrics"]["balanced_accuracy"])
    assert r["unperturbed"]["c02_front"]["balanced_accuracy"] == pytest.approx(
        m["groups"]["rows"]["c02_front"]["metrics"]["balanced_accuracy"])
    for name in chosen:
        rows = r["perturbations"][name]
        assert list(rows) == groups
        for g in groups:
            assert set(rows[g]) == {"frames", "balanced_accuracy", "walking_recall", "standing_recall", "auroc", "drop",
                                    "walking_recall_change", "standing_recall_change"}
            before = r["unperturbed"][g]
            assert rows[g]["drop"] == pytest.approx(before["balanced_accuracy"] - rows[g]["balanced_accuracy"])
            for c in ("walking", "standing"):
                if before[f"{c}_recall"] is None or rows[g][f"{c}_recall"] is None:
                    assert rows[g][f"{c}_recall_change"] is None
                else:
                    change = rows[g][f"{c}_recall"] - before[f"{c}_recall"]
                    assert rows[g][f"{c}_recall_change"] == pytest.approx(change)
    assert r["perturbations"]["fps_15"]["overall"]["frames"] == pytest.approx(185 / 2, abs=4)  # half the frames
    assert r["perturbations"]["mirrored"]["overall"]["frames"] == 185
    table = (out / "robustness.md").read_text()
    assert "| group | unperturbed | hip_narrow | fps_15 | mirrored |" in table
    front = r["perturbations"]["hip_narrow"]["c02_front"]
    assert f"{front['balanced_accuracy']:.3f} ({front['drop']:.3f})" in table.split("| c02_front |")[1].splitlines()[0]
    costs = table.split("## Which class each change costs")[1].split("| c02_front |")[1].splitlines()[0]
    assert f"{front['walking_recall_change']:+.3f} / {front['standing_recall_change']:+.3f}" in costs
    assert (out / "plots" / "robustness.png").stat().st_size > 1000
    assert (out / "plots" / "robustness_classes.png").stat().st_size > 1000
    tags = {"images": set(), "scalars": set()}
    for events in (out / "tensorboard").glob("events.out.tfevents.*"):
        found = EventAccumulator(str(events)).Reload().Tags()
        for kind in tags:
            tags[kind] |= set(found[kind])
    assert {"robustness/drops", "robustness/classes"} <= tags["images"]
    assert {f"robustness/{n}/{g}/{k}" for n in chosen for g in groups
            for k in ("balanced_accuracy", "walking_recall", "standing_recall")} <= tags["scalars"]


def test_an_unknown_perturbation_is_named_before_any_prediction(ckpt, clips, tmp_path):
    with pytest.raises(InputError, match="perturb: unknown perturbation 'hips_wide'"):
        evaluate_files(config(ckpt, *clips, tmp_path / "ev", perturb=["hip_wide", "hips_wide"], ckpt_path="nowhere"))
    assert not (tmp_path / "ev" / "predictions.csv").exists()


def test_without_perturb_there_is_no_robustness_section(ckpt, clips, tmp_path):
    evaluate_files(config(ckpt, *clips, tmp_path / "ev"))
    assert "robustness" not in json.loads((tmp_path / "ev" / "metrics.json").read_text())
    assert not (tmp_path / "ev" / "robustness.md").exists()


def test_the_same_perturbation_draws_the_same_way_on_every_run(unperturbed):
    cfg, _ = unperturbed
    first = predictions(cfg, PERTURBATIONS["jitter_x2"])
    assert predictions(cfg, PERTURBATIONS["jitter_x2"]) == first
    assert predictions(OmegaConf.merge(cfg, {"perturb_seed": 1}), PERTURBATIONS["jitter_x2"]) != first
    assert np.all([len(v[0]) for v in first.values()])


def test_perturb_without_labelled_files_is_an_error(ckpt, tmp_path):
    from pedstate.evaluation.run import evaluate_checkpoint

    cfg = config(ckpt, "x", "y", tmp_path / "ev", perturb="default", input=None, data={"_target_": "nowhere"})
    with pytest.raises(InputError, match="perturb: the robustness report re-scores labelled pose files"):
        evaluate_checkpoint(cfg)


def test_the_heatmap_draws_the_drops_on_a_diverging_scale_centred_at_zero_with_each_cell_annotated():
    pytest.importorskip("matplotlib")
    from pedstate.evaluation.plots import robustness_figure

    base = {"overall": {"balanced_accuracy": 0.9}, "c02": {"balanced_accuracy": 0.8}}
    report = {"unperturbed": base, "perturbations": {
        "hip_narrow": {"overall": {"balanced_accuracy": 0.8, "drop": 0.1},
                       "c02": {"balanced_accuracy": 0.6, "drop": 0.2}},
        "mirrored": {"overall": {"balanced_accuracy": 0.95, "drop": -0.05},
                     "c02": {"balanced_accuracy": None, "drop": None}}}}
    ax = robustness_figure(report).axes[0]
    image = ax.images[0]
    assert image.cmap.name == "RdBu_r" and image.get_clim() == (-0.2, 0.2)
    drops = np.ma.filled(image.get_array(), np.nan)
    assert drops[0].tolist() == [0.1, -0.05] and drops[1, 0] == 0.2 and np.isnan(drops[1, 1])
    assert sorted(t.get_text() for t in ax.texts) == ["+0.100\n0.800", "+0.200\n0.600", "-0.050\n0.950"]
    assert "drop" in ax.get_title() and [t.get_text() for t in ax.get_xticklabels()] == ["hip_narrow", "mirrored"]


def test_the_class_heatmaps_draw_each_recall_change_red_where_that_class_is_missed_more_often():
    pytest.importorskip("matplotlib")
    from pedstate.evaluation.plots import robustness_classes_figure
    from pedstate.evaluation.robustness import with_drops

    base = with_drops({"overall": {"walking_recall": 0.9, "standing_recall": 0.8},
                       "c02": {"walking_recall": 0.8, "standing_recall": None}}, None)
    long = with_drops({"overall": {"walking_recall": 0.7, "standing_recall": 0.85},
                       "c02": {"walking_recall": 0.9, "standing_recall": 0.5}}, base)
    walking, standing = robustness_classes_figure({"unperturbed": base, "perturbations": {"limbs_long": long}}).axes[:2]
    assert walking.images[0].cmap.name == standing.images[0].cmap.name == "RdBu"  # low (worse) is red
    assert np.ma.filled(walking.images[0].get_array(), np.nan)[:, 0] == pytest.approx([-0.2, 0.1])
    cost = np.ma.filled(standing.images[0].get_array(), np.nan)[:, 0]
    assert cost[0] == pytest.approx(0.05) and np.isnan(cost[1])  # no unperturbed standing recall: blank
    assert sorted(t.get_text() for t in walking.texts) == ["+0.100\n0.900", "-0.200\n0.700"]
    assert [t.get_text() for t in standing.get_yticklabels()] == ["overall (0.800)", "c02 (–)"]
