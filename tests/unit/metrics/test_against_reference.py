"""The library-computed metrics (torchmetrics' per-class rates, confusion matrix and calibration
error) against direct NumPy references, on random inputs and on the edge cases: no frame, one
frame, one class only, probabilities exactly at the threshold or on a bin edge, other thresholds."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from pedstate.metrics.calibration import calibration_bins, expected_calibration_error
from pedstate.metrics.frame_metrics import class_predictions, confusion_matrix, frame_metrics


def safe(a, b) -> float:
    return float(a / b) if b else 0.0


def reference(p: np.ndarray, y: np.ndarray, th: float) -> dict:
    """Each class predicted by its own probability above its own threshold (float32, as the
    network's outputs), walking where p > th, standing where 1 - p > 1 - th."""
    walk, stand = p > np.float32(th), (np.float32(1) - p) > np.float32(1 - th)
    out = {"accuracy": np.mean(walk == (y == 1))}
    for name, pred, truth in (("walking", walk, y == 1), ("standing", stand, y == 0)):
        tp, fp, fn = np.sum(pred & truth), np.sum(pred & ~truth), np.sum(~pred & truth)
        prec, rec = safe(tp, tp + fp), safe(tp, tp + fn)
        out |= {f"{name}_precision": prec, f"{name}_recall": rec, f"{name}_f1": safe(2 * tp, 2 * tp + fp + fn)}
    out["balanced_accuracy"] = (out["walking_recall"] + out["standing_recall"]) / 2
    out["macro_f1"] = (out["walking_f1"] + out["standing_f1"]) / 2
    return out


def cases():
    rng = np.random.default_rng(0)
    out = []
    for n, walk_frac, th, kind in [
            (500, 0.5, 0.5, "uniform"), (500, 0.87, 0.5, "rounded"), (300, 0.2, 0.3, "uniform"),
            (300, 0.6, 0.8, "rounded"), (200, 0.5, 0.5, "at_threshold"), (200, 0.5, 0.3, "at_threshold"),
            (50, 1.0, 0.5, "uniform"), (50, 0.0, 0.5, "uniform"), (40, 1.0, 0.5, "ones"),  # one class only
            (1, 1.0, 0.5, "uniform"), (1, 0.0, 0.7, "at_threshold")]:
        y = (rng.random(n) < walk_frac).astype(np.int64)
        p = rng.random(n)
        if kind == "rounded":
            p = np.round(p, 1)
        elif kind == "at_threshold":
            p[: (n + 1) // 2] = th
        elif kind == "ones":
            p = np.ones(n)
        out.append(pytest.param(p.astype(np.float32), y, th, id=f"{n}-{walk_frac}-{th}-{kind}"))
    return out


@pytest.mark.parametrize("p,y,th", cases())
def test_frame_metrics_match_the_reference(p, y, th):
    got = frame_metrics(torch.from_numpy(p), torch.from_numpy(y), th)
    want = reference(p, y, th)
    assert got["frames"] == len(y)
    for k, v in want.items():
        assert got[k] == pytest.approx(v, abs=1e-6), k
    # the means over the classes are taken from the per-class figures as logged, exactly
    assert got["balanced_accuracy"] == 0.5 * (got["walking_recall"] + got["standing_recall"])
    assert got["macro_f1"] == 0.5 * (got["walking_f1"] + got["standing_f1"])


def test_no_frame_gives_the_counts_only():
    assert frame_metrics(torch.zeros(0), torch.zeros(0, dtype=torch.long)).keys() == {"frames", "walking_fraction"}


def test_a_frame_at_the_threshold_is_neither_class():
    assert class_predictions(torch.tensor([0.3, 0.30001, 0.2]), 0.3).tolist() == [[0, 0], [0, 1], [1, 0]]


@pytest.mark.parametrize("p,y,th", cases())
def test_confusion_matrix_matches_the_reference(p, y, th):
    for q in (p, p.astype(np.float64)):  # compared in their own precision (float32 0.7 is below 0.7)
        pred = q >= th  # walking from the threshold up, as the figure counts it
        want = [[int(np.sum(~pred & (y == 0))), int(np.sum(pred & (y == 0)))],
                [int(np.sum(~pred & (y == 1))), int(np.sum(pred & (y == 1)))]]
        assert confusion_matrix(q, y, th) == want


def test_confusion_matrix_of_no_frame():
    assert confusion_matrix(np.zeros(0), np.zeros(0, dtype=np.int64)) == [[0, 0], [0, 0]]


def binned_ece(p: np.ndarray, y: np.ndarray, bins: int) -> float:
    """The ECE of the reliability diagram's bins (``calibration_bins``)."""
    _, mean_p, frac, n = calibration_bins(p, y, bins)
    seen = n > 0
    return float(np.sum(np.abs(mean_p[seen] - frac[seen]) * n[seen]) / n.sum())


@pytest.mark.parametrize("seed,n,bins", [(0, 1, 10), (1, 7, 10), (2, 1000, 10), (3, 1000, 5), (4, 5000, 15)])
def test_ece_is_the_reliability_bins_gap_off_the_edges(seed, n, bins):
    rng = np.random.default_rng(seed)
    p = rng.random(n).astype(np.float32).astype(np.float64)  # network outputs: none on a float64 edge
    y = (rng.random(n) < p ** 1.5).astype(np.int64)
    assert expected_calibration_error(p, y, bins) == pytest.approx(binned_ece(p, y, bins), abs=1e-12)


def test_ece_puts_certainty_in_a_bin_of_its_own():
    # torchmetrics' last bin holds P = 1 alone; the reliability diagram folds it into [0.9, 1]
    p, y = np.array([0.95, 0.95, 1.0, 1.0]), np.array([1, 1, 1, 0])
    assert expected_calibration_error(p, y) == pytest.approx((2 * 0.05 + 2 * 0.5) / 4)
    assert binned_ece(p, y, 10) == pytest.approx(abs(0.975 - 0.75))


def test_ece_of_no_frame_is_zero():
    assert expected_calibration_error(np.zeros(0), np.zeros(0, dtype=np.int64)) == 0.0
