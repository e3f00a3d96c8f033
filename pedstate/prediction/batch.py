"""Causal whole-track prediction: every frame of every track predicted exactly once.

Each track runs from its first frame with a fresh recurrent state, through
``MotionStateNet.forward`` in eval mode. A unidirectional RNN over a whole track gives
at step t what ``step`` gives after t+1 calls, so this is how the model runs in a car.
"""

from __future__ import annotations

import numpy as np
import torch

from pedstate.features import FeatureConfig
from pedstate.metrics.track_metrics import TrackPrediction
from pedstate.model import MotionStateNet
from pedstate.sequences import TrackFeatures, collate
from pedstate.tracks.track import Track


def predict_features(net: MotionStateNet, feats: list[dict[str, np.ndarray]], batch_size: int = 64) -> list[np.ndarray]:
    """Walking probabilities (T_i,) for whole feature sequences {group: (T_i, d)}.

    Tracks are batched by length (less padding); padding sits at the end of each row, so a
    unidirectional RNN's outputs at real steps never see it.
    """
    return _per_track(net, feats, batch_size, lambda logits: logits.softmax(-1)[..., 1])


def predict_margins(net: MotionStateNet, feats: list[dict[str, np.ndarray]], batch_size: int = 64) -> list[np.ndarray]:
    """The walking-minus-standing logit (T_i,) of each frame, as ``predict_features`` batches them,
    divided by the net's temperature as its probabilities are (P(walking) = sigmoid of it)."""
    return _per_track(net, feats, batch_size, lambda logits: logits[..., 1] - logits[..., 0])


@torch.no_grad()
def _per_track(net: MotionStateNet, feats: list[dict[str, np.ndarray]], batch_size: int, of_logits) -> list[np.ndarray]:
    net.eval()
    device = next(net.parameters()).device
    order = np.argsort([-len(next(iter(f.values()))) for f in feats], kind="stable")
    out: list[np.ndarray] = [None] * len(feats)  # type: ignore[list-item]
    for start in range(0, len(order), batch_size):
        idx = order[start : start + batch_size]
        items = [(feats[i], np.zeros(len(next(iter(feats[i].values()))), np.int64)) for i in idx]
        batch = collate(items)
        logits, _ = net({g: x.to(device) for g, x in batch["features"].items()}, batch["mask"].to(device))
        p = of_logits(logits).cpu().numpy()
        for row, i in enumerate(idx):
            out[i] = p[row, : len(items[row][1])].astype(np.float64)
    return out


def predict_tracks(net: MotionStateNet, tracks: list[Track], features: FeatureConfig,
                   batch_size: int = 64) -> list[TrackPrediction]:
    """Features of each track (no flip) -> causal predictions of all its frames."""
    feats = [TrackFeatures.of(t, features, flip=False).features for t in tracks]
    probs = predict_features(net, feats, batch_size)
    return [TrackPrediction(t.key, t.frames, p, t.labels.astype(np.int64), t.heights,
                            t.occlusion.astype(np.int64)) for t, p in zip(tracks, probs)]
