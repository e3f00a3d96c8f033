"""Training learns, and the advertised logger and loss-weighting options work end to end."""

from __future__ import annotations

import csv
import json
import re
from functools import partial
from pathlib import Path

import numpy as np
import pytest
import torch

from pedstate.features import FeatureConfig, group_dims
from pedstate.model import MotionStateNet
from pedstate.training.module import MotionStateModule
from tests.helpers.cli import TINY, run_cli

# Small enough for the suite (seconds of training on one thread), large enough to learn reliably:
# 64 videos (5,758 test frames, 472 of them standing), 20 epochs of batches of 8. On generator
# version 9 seeds 0 and 1 gave balanced accuracy 0.756 and 0.733, AUROC 0.785 and 0.782; 48 videos
# left 242 standing test frames, too few to score (0.62, AUROC 0.55, where version 7 gave 0.78).
LEARN = ["data.num_videos=64", "loader.batch_size=8", "trainer.max_epochs=20", "seed=0",
         "trainer.enable_progress_bar=false", "plots=false"]


@pytest.fixture(scope="module")
def cache(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("cache")


def test_a_small_default_run_beats_the_majority_baseline(cache, tmp_path):
    """A network answering a constant, or 0.5, scores balanced accuracy 0.5 and AUROC 0.5 here."""
    run_cli("pedstate.train", *LEARN, f"hydra.run.dir={tmp_path}", cache=cache, timeout=600)
    m = json.loads((tmp_path / "metrics.json").read_text())
    test, baseline = m["test"], m["majority_baseline"]
    assert test["frames"] == baseline["frames"] > 3000
    assert baseline["balanced_accuracy"] == 0.5 and baseline["standing_recall"] == 0.0
    assert test["balanced_accuracy"] >= baseline["balanced_accuracy"] + 0.15, test
    assert test["auroc"] >= 0.7 and test["standing_recall"] >= 0.4 and test["walking_recall"] >= 0.6, test


def test_csv_logger_and_class_weighted_loss(cache, tmp_path):
    """``logger=csv``: Lightning's metrics.csv with the run's losses and metrics, and no TensorBoard
    events; ``loader.balance=weight``: the loss weights are total / (2 x class count) of the
    training frames."""
    proc = run_cli("pedstate.train", *TINY, "logger=csv", "loader.balance=weight", "trainer.log_every_n_steps=1",
                   f"hydra.run.dir={tmp_path}", cache=cache)
    rows = list(csv.DictReader((tmp_path / "csv" / "metrics.csv").open()))
    assert {"train/loss", "val/loss", "val/balanced_accuracy", "test/balanced_accuracy", "epoch"} <= set(rows[0])
    val = [float(r["val/balanced_accuracy"]) for r in rows if r["val/balanced_accuracy"]]
    assert len(val) == 2  # one per epoch
    test = [float(r["test/balanced_accuracy"]) for r in rows if r["test/balanced_accuracy"]]
    assert test == pytest.approx([json.loads((tmp_path / "metrics.json").read_text())["test"]["balanced_accuracy"]])
    assert not list(tmp_path.rglob("events.out.tfevents.*"))
    log = proc.stdout + proc.stderr
    walking, standing = map(int, re.search(r"train: .*? (\d+) walking / (\d+) standing labelled frames", log).groups())
    weights = re.search(r"loss weights, standing ([\d.]+) / walking ([\d.]+)", log).groups()
    total = walking + standing
    assert [float(w) for w in weights] == pytest.approx([total / (2 * standing), total / (2 * walking)], abs=1e-6)


def test_weighted_loss_is_the_weighted_mean_of_frame_losses():
    """By hand: sum over labelled frames of w[y] * -log p[y], divided by the sum of w[y]."""
    dims = group_dims(FeatureConfig(groups=["position"]))
    module = MotionStateModule(MotionStateNet(dims), partial(torch.optim.Adam), class_weights=torch.tensor([3.0, 0.6]))
    logits = torch.tensor([[[2.0, -1.0], [0.5, 0.5], [-1.0, 1.0], [0.0, 3.0]]])
    labels = torch.tensor([[0, 1, -1, 1]])  # the third frame is unlabelled
    p = np.exp(logits[0].numpy()) / np.exp(logits[0].numpy()).sum(-1, keepdims=True)
    w = {0: 3.0, 1: 0.6}
    frames = [(0, 0), (1, 1), (3, 1)]
    expected = sum(-w[y] * np.log(p[t, y]) for t, y in frames) / sum(w[y] for _, y in frames)
    assert module.loss(logits, labels).item() == pytest.approx(expected, rel=1e-6)
