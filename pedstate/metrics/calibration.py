"""Calibration of P(walking): per-bin observed walking fractions and the expected calibration error."""

from __future__ import annotations

import numpy as np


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
    """Frame-weighted mean |P(walking) - observed walking fraction| over equal-width bins.

    >>> round(expected_calibration_error(np.array([0.9, 0.9, 0.1, 0.1]), np.array([1, 0, 0, 0])), 3)
    0.25
    """
    _, mean_p, frac, n = calibration_bins(np.asarray(p, np.float64), y, bins)
    full = n > 0
    return float(np.sum(n[full] * np.abs(mean_p[full] - frac[full])) / max(n.sum(), 1))
