"""Frame metrics against a direct NumPy reference, over several cases."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from pedstate.metrics import FrameMetrics, frame_metrics
from pedstate.metrics.frame_metrics import majority_baseline


def reference(p: np.ndarray, y: np.ndarray) -> dict:
    pred = p >= 0.5
    tp, tn = np.sum(pred & (y == 1)), np.sum(~pred & (y == 0))
    fp, fn = np.sum(pred & (y == 0)), np.sum(~pred & (y == 1))
    safe = lambda a, b: a / b if b else 0.0  # noqa: E731
    prec, rec, sprec, srec = safe(tp, tp + fp), safe(tp, tp + fn), safe(tn, tn + fn), safe(tn, tn + fp)
    f1, sf1 = safe(2 * prec * rec, prec + rec), safe(2 * sprec * srec, sprec + srec)
    # AUROC as the probability that a random walking frame outranks a random standing one.
    pos, neg = p[y == 1], p[y == 0]
    auroc = np.mean((pos[:, None] > neg[None]) + 0.5 * (pos[:, None] == neg[None]))
    return {"accuracy": (tp + tn) / len(y), "walking_precision": prec, "walking_recall": rec, "walking_f1": f1,
            "standing_precision": sprec, "standing_recall": srec, "standing_f1": sf1,
            "balanced_accuracy": (rec + srec) / 2, "macro_f1": (f1 + sf1) / 2, "auroc": auroc}


@pytest.mark.parametrize("seed,walk_frac", [(0, 0.5), (1, 0.87), (2, 0.1), (3, 0.99)])
def test_matches_reference(seed, walk_frac):
    rng = np.random.default_rng(seed)
    y = (rng.random(400) < walk_frac).astype(int)
    p = np.clip(0.3 * y + rng.random(400) * 0.7, 0, 1).astype(np.float32)
    got = frame_metrics(torch.from_numpy(p), torch.from_numpy(y))
    for k, v in reference(p, y).items():
        assert got[k] == pytest.approx(v, abs=1e-5), k


def test_accumulator_skips_unknown_and_matches_one_shot():
    rng = np.random.default_rng(0)
    p, y = torch.rand(4, 30), torch.from_numpy(rng.integers(-1, 2, (4, 30)))
    m = FrameMetrics()
    m.update(p[:2], y[:2])
    m.update(p[2:], y[2:])
    keep = y != -1
    assert m.compute() == pytest.approx(frame_metrics(p[keep], y[keep]))


def test_majority_baseline_is_the_constant_answer():
    y = torch.tensor([1] * 868 + [0] * 132)
    b = majority_baseline(y, 1)
    assert b["accuracy"] == pytest.approx(0.868) and b["walking_recall"] == 1.0
    assert b["balanced_accuracy"] == 0.5 and b["auroc"] == 0.5


def reference_average_precision(p: np.ndarray, y: np.ndarray) -> float:
    """Average precision as scikit-learn defines it: sum over the distinct thresholds, from the
    highest down, of (recall gained) x (precision there); tied scores enter together."""
    ap, tp_before = 0.0, 0
    for t in np.unique(p)[::-1]:
        predicted = p >= t
        tp = int(np.sum(predicted & (y == 1)))
        ap += (tp - tp_before) / y.sum() * tp / predicted.sum()
        tp_before = tp
    return ap


def test_average_precision_matches_the_reference():
    # scikit-learn's documented example: average_precision_score([0, 0, 1, 1], [0.1, 0.4, 0.35, 0.8]) = 0.83
    got = frame_metrics(torch.tensor([0.1, 0.4, 0.35, 0.8]), torch.tensor([0, 0, 1, 1]))["walking_average_precision"]
    assert got == pytest.approx((1 / 2) * 1 + (1 / 2) * (2 / 3))  # thresholds 0.8 then 0.35
    assert reference_average_precision(np.array([0.1, 0.4, 0.35, 0.8]), np.array([0, 0, 1, 1])) == pytest.approx(got)
    for seed, walk_frac in [(0, 0.5), (1, 0.87), (2, 0.1)]:
        rng = np.random.default_rng(seed)
        y = (rng.random(500) < walk_frac).astype(int)
        p = np.round(np.clip(0.3 * y + rng.random(500) * 0.7, 0, 1), 2).astype(np.float32)  # many ties
        got = frame_metrics(torch.from_numpy(p), torch.from_numpy(y))["walking_average_precision"]
        assert got == pytest.approx(reference_average_precision(p, y), abs=1e-5), seed
