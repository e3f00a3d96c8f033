"""Padding variable-length sequences into one batch with a mask of real steps."""

from __future__ import annotations

import numpy as np
import torch

from pedstate.tracks.track import UNKNOWN


def collate(items) -> dict:
    """[(features {g: (T_i, d)}, labels (T_i,))] -> batch.

    Returns ``features`` {g: (B, T, d) float}, ``labels`` (B, T) long with UNKNOWN (-1)
    at padding, and ``mask`` (B, T) bool, True at real steps (padding never feeds BatchNorm).
    """
    lengths = [len(lab) for _, lab in items]
    B, T = len(items), max(lengths)
    labels = np.full((B, T), UNKNOWN, np.int64)
    mask = np.zeros((B, T), bool)
    feats = {g: np.zeros((B, T, x.shape[1]), np.float32) for g, x in items[0][0].items()}
    for b, ((f, lab), n) in enumerate(zip(items, lengths)):
        labels[b, :n] = lab
        mask[b, :n] = True
        for g, x in f.items():
            feats[g][b, :n] = x
    return {
        "features": {g: torch.from_numpy(x) for g, x in feats.items()},
        "labels": torch.from_numpy(labels),
        "mask": torch.from_numpy(mask),
    }
