"""Every labelled frame of pose files, with its prediction where it has one: a labelled frame
without a prediction counts as wrong at the threshold, and as P(walking) = 0.5 for AUROC and
average precision (as ``../shared/realdev/score.py`` counts them); how many there are is the
coverage.

Example:
    >>> frames = LabelledFrames.of({("a", "1", 0): 1, ("a", "1", 1): 0, ("b", "2", 5): 1},
    ...                            {("a", "1", 0): 0.9, ("a", "1", 1): 0.2})
    >>> frames.coverage()["missing_walking"], round(frames.scored(0.5)["accuracy"], 3), frames.majority
    (1, 0.667, 1)
    >>> frames.scores(0.5)["confusion_matrix"]["counts"]
    [[1, 0], [1, 1]]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from pedstate.metrics.frame_metrics import array_metrics, confusion_matrix, defined, majority_baseline
from pedstate.tracks.labels import Key


def scored_against(p: np.ndarray, y: np.ndarray, have: np.ndarray, threshold: float) -> dict:
    """``array_metrics`` of every labelled frame, those without a prediction (``have`` False)
    wrong at the threshold and P(walking) = 0.5 for the ranking metrics.

    >>> m = scored_against(np.array([0.9, 0.2, 0.0]), np.array([1, 0, 1]), np.array([True, True, False]), 0.5)
    >>> round(m["accuracy"], 3), m["walking_recall"], m["auroc"]
    (0.667, 0.5, 1.0)
    """
    decided = array_metrics(np.where(have, p, 1.0 - y), y, threshold)  # 1 - y: the wrong class
    ranked = array_metrics(np.where(have, p, 0.5), y, threshold)
    for key in ("auroc", "walking_average_precision", "standing_average_precision"):
        decided.pop(key, None)
        if key in ranked:
            decided[key] = ranked[key]
    return decided


@dataclass(frozen=True)
class LabelledFrames:
    """The labelled frames in (clip, track, frame) order: ``y`` the label, ``have`` whether predict
    gave the frame a p_walking, ``p`` that p_walking (0.5 where none)."""

    keys: list[Key]
    y: np.ndarray
    have: np.ndarray
    p: np.ndarray

    @classmethod
    def of(cls, labels: dict[Key, int], predicted: dict[Key, float]) -> LabelledFrames:
        """``labels`` ({key: 1 walking / 0 standing}) against ``predicted`` ({key: p_walking})."""
        keys = sorted(labels)
        return cls(keys, np.array([labels[k] for k in keys], np.int64), np.array([k in predicted for k in keys], bool),
                   np.array([predicted.get(k, 0.5) for k in keys], np.float64))

    def subset(self, idx: list[int]) -> LabelledFrames:
        return LabelledFrames([self.keys[i] for i in idx], self.y[idx], self.have[idx], self.p[idx])

    @property
    def majority(self) -> int:
        """The labels' majority class (1 walking on a tie)."""
        return int(self.y.mean() >= 0.5)

    def scored(self, threshold: float) -> dict:
        return scored_against(self.p, self.y, self.have, threshold)

    def scores(self, threshold: float) -> dict:
        """The protocol's entries of every labelled frame: its metrics, the majority baseline (the
        labels' majority class), the confusion matrix (a frame without a prediction in the wrong
        column) and the coverage."""
        metrics = self.scored(threshold)
        counts = confusion_matrix(np.where(self.have, self.p, 1.0 - self.y), self.y, threshold)
        return {"metrics": metrics,
                "majority_baseline": defined(majority_baseline(torch.from_numpy(self.y), self.majority)),
                "confusion_matrix": {"rows_truth_cols_predicted": ["standing", "walking"], "counts": counts},
                "coverage": self.coverage(), "majority_class": "walking" if self.majority else "standing"}

    def coverage(self) -> dict:
        """How many labelled frames have a prediction, and of those without, how many of each class."""
        y, have = self.y, self.have
        return {"labelled": int(len(y)), "predicted": int(have.sum()), "missing": int((~have).sum()),
                "missing_walking": int((~have & (y == 1)).sum()), "missing_standing": int((~have & (y == 0)).sum()),
                "fraction": float(have.mean()) if len(y) else 0.0}
