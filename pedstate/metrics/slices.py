"""Frame metrics sliced by box height and by occlusion level."""

from __future__ import annotations

import numpy as np

from pedstate.metrics.frame_metrics import array_metrics
from pedstate.tracks.track import OCCLUSION

HEIGHT_BINS = (0.0, 50.0, 100.0, 200.0, float("inf"))  # box height, pixels


def height_bin_names(edges=HEIGHT_BINS) -> list[str]:
    """Names of box-height bins.

    >>> height_bin_names((0, 50, float("inf")))
    ['<50px', '>=50px']
    """
    names = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        names.append(f"<{hi:g}px" if lo <= 0 else f">={lo:g}px" if hi == float("inf") else f"{lo:g}-{hi:g}px")
    return names


def sliced_metrics(p: np.ndarray, y: np.ndarray, height: np.ndarray, occlusion: np.ndarray,
                   threshold: float = 0.5, height_edges=HEIGHT_BINS) -> dict:
    """``frame_metrics`` per box-height bin and per occlusion level (slices with no frame omitted)."""
    hbin = np.digitize(height, height_edges[1:-1], right=False)
    out: dict[str, dict] = {"height": {}, "occlusion": {}}
    for i, name in enumerate(height_bin_names(height_edges)):
        if np.any(hbin == i):
            out["height"][name] = array_metrics(p[hbin == i], y[hbin == i], threshold)
    for name, level in OCCLUSION.items():
        if np.any(occlusion == level):
            out["occlusion"][name] = array_metrics(p[occlusion == level], y[occlusion == level], threshold)
    return out
