"""Evaluation: extra metrics against direct references, causal prediction, the CLI."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from pedstate.errors import InputError
from pedstate.evaluation.protocol import evaluate_predictions
from pedstate.evaluation.run import data_config
from pedstate.features import FeatureConfig, group_dims
from pedstate.metrics import frame_metrics
from pedstate.metrics.calibration import expected_calibration_error
from pedstate.metrics.frame_metrics import confusion_matrix
from pedstate.metrics.slices import HEIGHT_BINS, sliced_metrics
from pedstate.metrics.track_metrics import TrackPrediction, flicker, transition_latency
from pedstate.model import MotionStateNet
from pedstate.prediction.batch import predict_features, predict_tracks
from tests.helpers.tracks import make_track


def pred(labels, p, frames=None, height=None, occlusion=None) -> TrackPrediction:
    labels = np.asarray(labels)
    T = len(labels)
    return TrackPrediction("v/t", np.arange(T) if frames is None else np.asarray(frames), np.asarray(p, float),
                           labels, np.full(T, 100.0) if height is None else np.asarray(height, float),
                           np.zeros(T, int) if occlusion is None else np.asarray(occlusion))


def random_preds(seed: int, n: int = 6) -> list[TrackPrediction]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        T = int(rng.integers(1, 80))
        labels = np.repeat(rng.integers(0, 2, 5), -(-T // 5))[:T]  # runs of states, some changes
        labels[rng.random(T) < 0.1] = -1
        out.append(pred(labels, rng.random(T), frames=np.cumsum(rng.integers(1, 3, T)),
                        height=rng.uniform(10, 400, T), occlusion=rng.integers(0, 3, T)))
    return out


# --- references: the definitions written out frame by frame -------------------------------------

def ref_confusion(p, y, th):
    m = [[0, 0], [0, 0]]
    for pi, yi in zip(p, y):
        m[int(yi)][int(pi >= th)] += 1
    return m


def ref_ece(p, y, bins):
    edges = np.linspace(0, 1, bins + 1)
    total = 0.0
    for i in range(bins):
        last = i == bins - 1
        sel = [j for j in range(len(p)) if edges[i] <= p[j] and (p[j] < edges[i + 1] or last)]
        if sel:
            total += len(sel) * abs(np.mean([p[j] for j in sel]) - np.mean([y[j] for j in sel]))
    return total / len(p)


def ref_latency(preds, th):
    lats, missed = [], 0
    for pr in preds:
        events, prev = [], None
        for i, lab in enumerate(pr.labels):
            if lab >= 0:
                if prev is not None and lab != prev:
                    events.append(i)
                prev = lab
        for k, start in enumerate(events):
            end = events[k + 1] if k + 1 < len(events) else len(pr.labels)
            for j in range(start, end):
                if (pr.p_walking[j] >= th) == (pr.labels[start] == 1):
                    lats.append(pr.frames[j] - pr.frames[start])
                    break
            else:
                missed += 1
    return lats, missed


def ref_flicker(preds, th):
    pc = tc = n = 0
    for pr in preds:
        scored = [(pr.p_walking[i] >= th, pr.labels[i]) for i in range(len(pr.labels)) if pr.labels[i] >= 0]
        pc += sum(a[0] != b[0] for a, b in zip(scored, scored[1:]))
        tc += sum(a[1] != b[1] for a, b in zip(scored, scored[1:]))
        n += len(scored)
    return 100 * pc / n, 100 * tc / n


# --- metrics ------------------------------------------------------------------------------------

@pytest.mark.parametrize("seed,th", [(0, 0.5), (1, 0.3), (2, 0.8)])
def test_confusion_and_ece_match_references(seed, th):
    rng = np.random.default_rng(seed)
    p = np.round(rng.random(300), 1 if seed == 1 else 6)  # seed 1: many values exactly on bin edges
    y = rng.integers(0, 2, 300)
    assert confusion_matrix(p, y, th) == ref_confusion(p, y, th)
    assert expected_calibration_error(p, y, 10) == pytest.approx(ref_ece(p, y, 10))


def test_ece_extremes():
    y = np.array([1, 0, 1, 0])
    assert expected_calibration_error(y.astype(float), y) == 0.0  # certain and right
    assert expected_calibration_error(1.0 - y, y) == 1.0  # certain and wrong


@pytest.mark.parametrize("labels,p,frames,expect", [
    ([1, 1, 1, 0, 0, 0], [.9, .9, .9, .9, .2, .2], None, {"median": 1.0, "missed": 0}),
    ([1, 1, 1, 0, 0, 0], [.9, .9, .9, .9, .2, .2], [0, 2, 4, 6, 8, 10], {"median": 2.0, "missed": 0}),
    ([1, 1, 0, 0], [.9, .2, .2, .2], None, {"median": 0.0, "missed": 0}),  # predicted early
    ([1, 1, 0, 0], [.9, .9, .9, .9], None, {"missed": 1}),  # never followed
    ([1, -1, -1, 0, 0], [.9, .9, .9, .9, .1], None, {"median": 1.0, "missed": 0}),  # change after unscored frames
    ([0, 0, 1, 1, 1, 0, 0], [.1, .1, .1, .8, .8, .8, .3], None, {"median": 1.0, "p90": 1.0, "transitions": 2}),
    ([1, 1, 1], [.1, .9, .1], None, {"transitions": 0, "missed": 0}),
])  # fmt: skip
def test_transition_latency_cases(labels, p, frames, expect):
    out = transition_latency([pred(labels, p, frames)])
    for k, v in expect.items():
        assert out[k] == v, (k, out)
    if "median" not in expect:
        assert "median" not in out


@pytest.mark.parametrize("seed", range(4))
def test_latency_and_flicker_match_references(seed):
    preds, th = random_preds(seed), 0.5
    lats, missed = ref_latency(preds, th)
    out = transition_latency(preds, th)
    assert (out["transitions"], out["missed"]) == (len(lats) + missed, missed)
    if lats:
        assert out["median"] == np.median(lats) and out["p90"] == pytest.approx(np.percentile(lats, 90))
    f = flicker(preds, th)
    assert (f["predicted_per_100"], f["truth_per_100"]) == pytest.approx(ref_flicker(preds, th))


@pytest.mark.parametrize("seed", range(2))
def test_slices_partition_the_frames_and_match_frame_metrics(seed):
    preds = random_preds(seed, 10)
    res = evaluate_predictions(preds)
    keep = [pr.labels >= 0 for pr in preds]
    p, y, h, occ = (np.concatenate([getattr(pr, a)[k] for pr, k in zip(preds, keep)])
                    for a in ("p_walking", "labels", "height", "occlusion"))
    for group in ("height", "occlusion"):
        assert sum(s["frames"] for s in res["slices"][group].values()) == len(y)
    ref = frame_metrics(torch.tensor(p[h < 50], dtype=torch.float32), torch.tensor(y[h < 50]))
    assert res["slices"]["height"]["<50px"] == pytest.approx(ref)
    part = sliced_metrics(p, y, h, occ)["occlusion"]["part"]
    ref = frame_metrics(torch.tensor(p[occ == 1], dtype=torch.float32), torch.tensor(y[occ == 1]))
    assert part == pytest.approx(ref)
    assert res["majority_baseline"]["walking_recall"] == 1.0 and res["majority_baseline"]["frames"] == len(y)
    assert "undefined" not in res["metrics"] and "undefined" not in res["majority_baseline"]
    assert res["frames"]["predicted"] == sum(len(pr.labels) for pr in preds)
    assert res["frames"]["scored"] == len(y) == res["metrics"]["frames"]
    assert res["frames"]["unscored"] == res["frames"]["predicted"] - len(y) > 0
    assert HEIGHT_BINS[0] == 0 and HEIGHT_BINS[-1] == float("inf")


def test_slices_figure_draws_each_slice_metric_and_no_bar_where_undefined():
    pytest.importorskip("matplotlib")
    from pedstate.evaluation.plots import slices_figure

    rng = np.random.default_rng(0)
    y = rng.integers(0, 2, 400)
    h = np.where(np.arange(400) < 100, 40.0, 150.0)
    y[:100] = 1  # the <50px slice holds walkers only: its standing recall and AUROC are undefined
    occ = np.zeros(400, np.int64)
    slices = sliced_metrics(np.clip(y * 0.6 + rng.random(400) * 0.5, 0, 1), y, h, occ)
    fig = slices_figure(slices)
    height_ax, occlusion_ax = fig.axes
    heights = [b.get_height() for b in height_ax.patches]  # per metric, one bar per slice
    names = list(slices["height"])
    for j, key in enumerate(("walking_recall", "standing_recall", "auroc")):
        for i, name in enumerate(names):
            drawn, want = heights[j * len(names) + i], slices["height"][name].get(key, np.nan)
            assert (np.isnan(drawn) and np.isnan(want)) or drawn == pytest.approx(want), (key, name)
    assert "standing_recall" in slices["height"]["<50px"]["undefined"]
    assert len(occlusion_ax.patches) == 3 * len(slices["occlusion"])


@pytest.mark.parametrize("present", [0, 1])
def test_one_class_leaves_the_other_class_metrics_undefined_not_zero(present):
    rng = np.random.default_rng(present)
    p, y = rng.random(50), np.full(50, present)
    pred = TrackPrediction("v/1", np.arange(50), p, y, np.full(50, 100.0), np.zeros(50, np.int64))
    res = evaluate_predictions([pred])
    m = res["metrics"]
    absent = ("standing_recall", "standing_f1") if present == 1 else ("walking_recall", "walking_f1")
    assert set(m["undefined"]) == {*absent, "balanced_accuracy", "macro_f1", "auroc", "walking_average_precision",
                                   "standing_average_precision"}
    assert not set(m) & set(m["undefined"])
    assert res["majority_baseline"]["undefined"] == m["undefined"]  # the baseline on the same frames
    kept = "walking_recall" if present == 1 else "standing_recall"
    ref = frame_metrics(torch.tensor(p, dtype=torch.float32), torch.tensor(y))
    assert m[kept] == pytest.approx(ref[kept]) and m["accuracy"] == pytest.approx(ref["accuracy"])


# --- causal prediction --------------------------------------------------------------------------

@pytest.mark.parametrize("rnn", ["gru", "lstm"])
def test_whole_track_prediction_equals_stepping(rnn):
    torch.manual_seed(0)
    net = MotionStateNet({"position": 20, "box": 5}, rnn=rnn, hidden_size=16).eval()
    rng = np.random.default_rng(0)
    feats = [{g: rng.normal(size=(T, d)).astype(np.float32) for g, d in (("position", 20), ("box", 5))}
             for T in (1, 7, 30, 12)]
    probs = predict_features(net, feats, batch_size=3)  # mixed lengths, padded batches
    for f, p in zip(feats, probs):
        assert p.shape == (len(f["box"]),)  # every frame exactly once
        state, stepped = None, []
        for t in range(len(p)):
            logits, state = net.step({g: torch.from_numpy(x[t : t + 1]) for g, x in f.items()}, state)
            stepped.append(logits.softmax(-1)[0, 1].item())
        np.testing.assert_allclose(p, stepped, atol=1e-5)


def test_predict_tracks_keeps_track_facts():
    cfg = FeatureConfig(groups=["position", "box"])
    tracks = [make_track(40, walking=True, seed=1), make_track(25, walking=False, seed=2)]
    net = MotionStateNet(group_dims(cfg)).eval()
    preds = predict_tracks(net, tracks, cfg)
    for t, pr in zip(tracks, preds):
        assert pr.key == t.key and len(pr.p_walking) == len(t) and np.all((pr.p_walking >= 0) & (pr.p_walking <= 1))
        np.testing.assert_array_equal(pr.labels, t.labels)
        np.testing.assert_allclose(pr.height, t.boxes[:, 3] - t.boxes[:, 1])


def test_no_data_and_no_training_config_says_what_to_pass(tmp_path):
    from omegaconf import OmegaConf

    with pytest.raises(InputError, match="pass data=default"):
        data_config(OmegaConf.create({"ckpt_path": str(tmp_path / "checkpoints" / "x.ckpt")}))


def test_missing_checkpoint_names_the_path(tmp_path):
    from omegaconf import OmegaConf

    from pedstate.evaluation.run import evaluate_checkpoint

    cfg = OmegaConf.create({"ckpt_path": str(tmp_path / "nope.ckpt"), "paths": {"output_dir": str(tmp_path)}})
    with pytest.raises(InputError, match="nope.ckpt.*checkpoint not found"):
        evaluate_checkpoint(cfg)


def test_labelled_frames_without_a_prediction_are_scored_wrong_beside_the_predicted_frames_alone():
    from pedstate.evaluation.coverage import LabelledFrames

    track = pred([1, 1, 0, 0, -1], [0.9, 0.4, 0.2, 0.1, 0.5])
    labels = {("v", "t", f): y for f, y in enumerate([1, 1, 0, 0])} | {("v", "t", 7): 1, ("v", "t", 8): 0}
    predicted = {("v", "t", f): float(p) for f, p in enumerate(track.p_walking)}
    plain = evaluate_predictions([track])
    r = evaluate_predictions([track], labelled=LabelledFrames.of(labels, predicted))
    assert r["metrics_predicted_frames"] == plain["metrics"]  # the predicted frames alone, unchanged
    assert r["coverage"] | {"fraction": 0} == {"labelled": 6, "predicted": 4, "missing": 2, "missing_walking": 1,
                                               "missing_standing": 1, "fraction": 0}
    assert r["metrics"]["frames"] == 6 and r["metrics"]["accuracy"] == pytest.approx(3 / 6)  # 0.4 and both missing
    assert r["confusion_matrix"]["counts"] == [[2, 1], [2, 1]]  # a missing frame in the wrong column
    assert r["majority_class"] == "walking" and r["majority_baseline"]["frames"] == 6
    assert r["ece"] == plain["ece"] and r["track_start"] == plain["track_start"]  # need a probability: predicted only
