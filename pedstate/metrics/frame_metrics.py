"""Per-frame walking/standing metrics, the paper's and the ones that separate a model
from always answering "walking" (86.8% of JAAD's test frames are walking)."""

from __future__ import annotations

import numpy as np
import torch
from torchmetrics import Metric
from torchmetrics.functional.classification import (
    binary_accuracy, binary_auroc, binary_average_precision, binary_confusion_matrix, binary_precision,
    binary_precision_recall_curve, binary_recall, multilabel_f1_score, multilabel_precision, multilabel_recall)

from pedstate.tracks.track import UNKNOWN

# The label order of the per-class figures: 0 standing, 1 walking.
CLASSES = ("standing", "walking")
# What frame_metrics and defined give beside the scores: the frames' counts and the names a missing
# class leaves undefined; in metrics.json, not charts (the counts are the same at every epoch).
COUNTS = ("frames", "walking_fraction", "undefined")


def frame_metrics(p_walking: torch.Tensor, target: torch.Tensor, threshold: float = 0.5) -> dict[str, float]:
    """Metrics of walking probabilities (N,) against labels (N,) in {0 standing, 1 walking}.

    Each per-class figure names its class: ``walking_precision`` (the paper's "precision", walking
    as the positive class) beside ``standing_precision``, and so for recall, F1 and average
    precision; ``accuracy``, ``balanced_accuracy``, ``macro_f1`` and ``auroc`` belong to both.

    Example:
        >>> m = frame_metrics(torch.tensor([0.9, 0.8, 0.3, 0.6]), torch.tensor([1, 1, 0, 0]))
        >>> round(m["balanced_accuracy"], 3), round(m["standing_recall"], 3)
        (0.75, 0.5)
    """
    p, y = p_walking.float(), target.long()
    out = {"frames": float(len(y)), "walking_fraction": y.float().mean().item()}
    if len(y) == 0:
        return out
    out["accuracy"] = binary_accuracy(p, y, threshold).item()
    preds, labels = class_predictions(p, threshold), torch.stack([1 - y, y], -1)
    per_class = {"precision": multilabel_precision(preds, labels, len(CLASSES), average=None),
                 "recall": multilabel_recall(preds, labels, len(CLASSES), average=None),
                 "f1": multilabel_f1_score(preds, labels, len(CLASSES), average=None)}
    for name, values in per_class.items():
        out |= {f"{c}_{name}": v.item() for c, v in zip(CLASSES, values)}
    # the unweighted means over both classes, in double precision (torchmetrics' "macro" takes the
    # mean in float32, and leaves out a class neither predicted nor present)
    out["balanced_accuracy"] = per_class["recall"].double().mean().item()
    out["macro_f1"] = per_class["f1"].double().mean().item()
    if 0 < y.sum() < len(y):  # ranking metrics need both classes
        out["auroc"] = binary_auroc(p, y).item()
        # each class's precision-recall curve summarised, that class ranked first
        out["walking_average_precision"] = binary_average_precision(p, y).item()
        out["standing_average_precision"] = binary_average_precision(1 - p, 1 - y).item()
    return out


def class_predictions(p: torch.Tensor, threshold: float = 0.5) -> torch.Tensor:
    """(N, 2) 0/1: whether each frame is predicted standing (column 0) and walking (column 1).

    Each class by its own probability above its own threshold, as a binary metric of that class
    reads it: walking where P(walking) > threshold, standing where 1 - P(walking) > 1 - threshold
    (a frame exactly at the threshold is neither).

    >>> class_predictions(torch.tensor([0.9, 0.5, 0.2])).tolist()
    [[0, 1], [0, 0], [1, 0]]
    """
    return torch.stack([(1 - p) > (1 - threshold), p > threshold], -1).long()


# What needs frames of a class: without it these are undefined, not 0.
RANKING = ("auroc", "walking_average_precision", "standing_average_precision")
NEEDS = {1: ("walking_recall", "walking_f1", "balanced_accuracy", "macro_f1", *RANKING),
         0: ("standing_recall", "standing_f1", "balanced_accuracy", "macro_f1", *RANKING)}


def defined(metrics: dict) -> dict:
    """``frame_metrics`` less what a class missing from the frames leaves undefined (a 0 there
    would read as a score), those names listed under "undefined".

    Example:
        >>> m = defined(frame_metrics(torch.tensor([0.9, 0.2]), torch.tensor([1, 1])))
        >>> m["accuracy"], m["undefined"]
        (0.5, ['standing_recall', 'standing_f1', 'balanced_accuracy', 'macro_f1', 'auroc', 'walking_average_precision', 'standing_average_precision'])
    """
    if not metrics.get("frames"):
        return metrics
    fraction = metrics["walking_fraction"]
    missing = [c for c, gone in ((1, fraction == 0.0), (0, fraction == 1.0)) if gone]
    undefined = list(dict.fromkeys(k for c in missing for k in NEEDS[c]))
    if not undefined:
        return metrics
    return {k: v for k, v in metrics.items() if k not in undefined} | {"undefined": undefined}


class FrameMetrics(Metric):
    """Accumulates walking probabilities of labelled real frames across batches (and processes).

    Example:
        >>> m = FrameMetrics()
        >>> m.update(torch.tensor([[0.9, 0.2, 0.5]]), torch.tensor([[1, 0, -1]]))
        >>> m.compute()["accuracy"]
        1.0
    """

    full_state_update = False

    def __init__(self, threshold: float = 0.5, **kwargs):
        super().__init__(**kwargs)
        self.threshold = threshold
        self.add_state("probs", default=[], dist_reduce_fx="cat")
        self.add_state("targets", default=[], dist_reduce_fx="cat")

    def update(self, p_walking: torch.Tensor, labels: torch.Tensor) -> None:
        keep = labels != UNKNOWN
        self.probs.append(p_walking[keep].detach().float())
        self.targets.append(labels[keep].detach().long())

    def values(self) -> tuple[torch.Tensor, torch.Tensor]:
        def cat(x, dtype):  # a list while accumulating; one tensor once synced across processes
            return x if isinstance(x, torch.Tensor) else torch.cat(x) if x else torch.zeros(0, dtype=dtype)
        return cat(self.probs, torch.float), cat(self.targets, torch.long)

    def compute(self) -> dict[str, float]:
        return frame_metrics(*self.values(), self.threshold)


def majority_baseline(target: torch.Tensor, majority: int) -> dict[str, float]:
    """The same metrics for always answering the training set's majority class."""
    return frame_metrics(torch.full_like(target, float(majority), dtype=torch.float), target)


def array_metrics(p: np.ndarray, y: np.ndarray, threshold: float = 0.5) -> dict:
    """``frame_metrics`` of NumPy arrays, less what a class missing from these frames leaves undefined."""
    p, y = torch.from_numpy(np.asarray(p, np.float32)), torch.from_numpy(np.asarray(y))
    return defined(frame_metrics(p, y, threshold))


def confusion_matrix(p: np.ndarray, y: np.ndarray, threshold: float = 0.5) -> list[list[int]]:
    """[[standing->standing, standing->walking], [walking->standing, walking->walking]] (rows: truth).

    >>> confusion_matrix(np.array([0.9, 0.2, 0.7, 0.1]), np.array([1, 1, 0, 0]))
    [[1, 1], [1, 1]]
    """
    pred = torch.from_numpy((np.asarray(p) >= threshold).astype(np.int64))  # walking from the threshold up
    return binary_confusion_matrix(pred, torch.from_numpy(np.asarray(y, np.int64))).tolist()


def precision_recall(p: np.ndarray, y: np.ndarray, threshold: float = 0.5) -> dict[str, dict]:
    """Each class as the positive one, where both classes occur: its precision-recall curve
    (NumPy arrays), average precision, prevalence ("chance") and the (precision, recall) that
    ``threshold`` on P(walking) gives it.

    >>> c = precision_recall(np.array([0.9, 0.8, 0.3, 0.6]), np.array([1, 1, 0, 0]))
    >>> sorted(c), round(c["walking"]["average_precision"], 3), c["standing"]["at_threshold"]
    (['standing', 'walking'], 1.0, (1.0, 0.5))
    """
    pt, yt = torch.from_numpy(np.asarray(p, np.float32)), torch.from_numpy(np.asarray(y, np.int64))
    out = {}
    for name, score, target, th in (("walking", pt, yt, threshold), ("standing", 1 - pt, 1 - yt, 1 - threshold)):
        if 0 < int(target.sum()) < len(target):
            prec, rec, _ = binary_precision_recall_curve(score, target)
            out[name] = {"precision": prec.numpy(), "recall": rec.numpy(),
                         "average_precision": binary_average_precision(score, target).item(),
                         "chance": target.float().mean().item(),
                         "at_threshold": (binary_precision(score, target, th).item(),
                                          binary_recall(score, target, th).item())}
    return out
