"""Calibration of P(walking): per-bin observed walking fractions, the expected calibration error,
and the temperature that calibrates a network's logits.

Example:
    >>> rng = np.random.default_rng(0)
    >>> margin = rng.normal(0, 3, 20000)                     # walking-minus-standing logits, too sure
    >>> y = (rng.random(20000) < 1 / (1 + np.exp(-margin / 2))).astype(int)  # the truth is half as sure
    >>> round(fit_temperature(margin, y), 1)
    2.0
"""

from __future__ import annotations

import numpy as np
import torch
from scipy.optimize import minimize_scalar
from torchmetrics.functional.classification import binary_calibration_error

# The temperatures searched (log-uniform): a fitted value at either end says the logits carry no
# usable confidence, not that the bound is right.
TEMPERATURE_RANGE = (0.01, 100.0)


def calibration_bins(p: np.ndarray, y: np.ndarray, bins: int = 10):
    """Per equal-width bin of P(walking): (edges, mean P, observed walking fraction, frames).

    Empty bins have NaN mean and fraction (and 0 frames).
    """
    edges = np.linspace(0.0, 1.0, bins + 1)
    idx = np.clip(np.digitize(p, edges[1:-1], right=False), 0, bins - 1)
    n = np.bincount(idx, minlength=bins).astype(np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_p = np.bincount(idx, weights=p, minlength=bins) / n
        frac = np.bincount(idx, weights=np.asarray(y, np.float64), minlength=bins) / n
    return edges, mean_p, frac, n.astype(np.int64)


def expected_calibration_error(p: np.ndarray, y: np.ndarray, bins: int = 10) -> float:
    """Frame-weighted mean |P(walking) - observed walking fraction| over equal-width bins
    (torchmetrics' ``BinaryCalibrationError``, L1 norm). Its bins are those ``calibration_bins``
    draws but for two things: P = 1 exactly is a bin of its own (the diagram folds it into the
    last), and its edges are ``torch.linspace``'s, a float64 ulp from NumPy's at a few (with 10
    bins 0.6 and 0.7), which moves only a P that sits exactly on such an edge.

    >>> round(expected_calibration_error(np.array([0.9, 0.9, 0.1, 0.1]), np.array([1, 0, 0, 0])), 3)
    0.25
    """
    p = torch.as_tensor(np.asarray(p, np.float64))
    if len(p) == 0:
        return 0.0
    return float(binary_calibration_error(p, torch.as_tensor(np.asarray(y, np.int64)), n_bins=bins, norm="l1"))


def nll(margin: np.ndarray, y: np.ndarray, temperature: float = 1.0) -> float:
    """Mean negative log-likelihood of labels ``y`` (1 walking) under P = sigmoid(margin / T).

    >>> round(nll(np.array([0.0]), np.array([1])), 4)  # log 2
    0.6931
    """
    z = np.asarray(margin, np.float64) / temperature
    # -log sigmoid(z) for walking, -log sigmoid(-z) for standing, without overflow
    return float(np.mean(np.logaddexp(0.0, np.where(np.asarray(y) == 1, -z, z))))


def fit_temperature(margin: np.ndarray, y: np.ndarray) -> float:
    """The temperature T > 0 minimising ``nll(margin, y, T)`` (temperature scaling, Guo et al. 2017).

    ``margin``: the walking-minus-standing logit of each labelled frame, before any temperature;
    ``y``: 1 walking, 0 standing. Both classes must occur."""
    margin, y = np.asarray(margin, np.float64), np.asarray(y)
    if len(margin) != len(y) or len(np.unique(y)) < 2:
        raise ValueError("fitting a temperature needs frames of both classes, one logit per label")
    lo, hi = np.log(TEMPERATURE_RANGE)
    res = minimize_scalar(lambda s: nll(margin, y, np.exp(s)), bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-8})  # fine: a refit of a calibrated net gives the same T
    return float(np.exp(res.x))
