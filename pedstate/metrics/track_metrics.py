"""Per-track metrics of causal predictions: how late the predicted state follows a
ground-truth walk/stand change (transition latency) and how often it changes (flicker).
Only scored frames (label 0 or 1) count; a prediction is "walking" at p >= threshold.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class TrackPrediction:
    """One track's walking probabilities beside what they are scored against (all (T,))."""

    key: str
    frames: np.ndarray
    p_walking: np.ndarray
    labels: np.ndarray  # 1 walking, 0 standing, -1 not scored
    height: np.ndarray | None  # box height, pixels (None: not known)
    occlusion: np.ndarray | None  # 0 none, 1 part, 2 full


def _scored(pred: TrackPrediction):
    idx = np.flatnonzero(pred.labels >= 0)
    return idx, pred.labels[idx]


def scored_frames(preds: list[TrackPrediction]) -> dict[str, np.ndarray]:
    """All scored frames of all tracks, concatenated: p, y, height, occlusion (None where unknown)."""
    keep = [pr.labels >= 0 for pr in preds]

    def cat(name):
        if not preds or any(getattr(pr, name) is None for pr in preds):
            return None if preds else np.zeros(0)
        return np.concatenate([getattr(pr, name)[k] for pr, k in zip(preds, keep)])

    return {"p": cat("p_walking"), "y": cat("labels").astype(np.int64), "height": cat("height"),
            "occlusion": cat("occlusion")}


def frame_counts(preds: list[TrackPrediction], scored: int) -> dict:
    """Frames predicted and scored, and why the two differ."""
    predicted = int(sum(len(pr.p_walking) for pr in preds))
    return {"predicted": predicted, "scored": scored, "unscored": predicted - scored,
            "note": "every frame of a track is predicted (the state runs through it causally, as online); only "
                    "frames labelled walking or standing are scored: the others are past data.max_occlusion, below "
                    "data.min_height, without a pose where data.require_pose, or without an action label"}


def transition_latency(preds: list[TrackPrediction], threshold: float = 0.5) -> dict:
    """Frames from each ground-truth change (the first scored frame of a new state) to the
    first frame at or after it where the prediction is that new state, searched until the
    next ground-truth change or the track's end; never reached = missed.

    >>> t = TrackPrediction("v/1", np.arange(6), np.array([.9, .9, .8, .3, .2, .2]),
    ...                     np.array([1, 1, 0, 0, 0, 0]), np.ones(6), np.zeros(6))
    >>> transition_latency([t])["median"]
    1.0
    """
    latencies, missed = [], 0
    for pr in preds:
        idx, lab = _scored(pr)
        changes = np.flatnonzero(lab[1:] != lab[:-1]) + 1
        walking = pr.p_walking >= threshold
        bounds = [*idx[changes], len(pr.labels)]
        for k, (start, end) in enumerate(zip(bounds[:-1], bounds[1:])):
            hit = np.flatnonzero(walking[start:end] == bool(lab[changes[k]]))
            if len(hit):
                latencies.append(int(pr.frames[start + hit[0]] - pr.frames[start]))
            else:
                missed += 1
    lat = np.asarray(latencies, np.float64)
    out = {"transitions": len(latencies) + missed, "missed": missed}
    if len(lat):
        out.update(median=float(np.median(lat)), p90=float(np.percentile(lat, 90)), mean=float(lat.mean()))
    return out


def flicker(preds: list[TrackPrediction], threshold: float = 0.5) -> dict:
    """State changes per 100 scored frames, predicted vs ground truth, between consecutive
    scored frames of a track.

    >>> t = TrackPrediction("v/1", np.arange(4), np.array([.9, .1, .9, .9]), np.array([1, 1, 1, 0]),
    ...                     np.ones(4), np.zeros(4))
    >>> flicker([t])
    {'predicted_per_100': 50.0, 'truth_per_100': 25.0, 'frames': 4}
    """
    pred_changes = true_changes = frames = 0
    for pr in preds:
        idx, lab = _scored(pr)
        walking = pr.p_walking[idx] >= threshold
        pred_changes += int(np.sum(walking[1:] != walking[:-1]))
        true_changes += int(np.sum(lab[1:] != lab[:-1]))
        frames += len(idx)
    per100 = lambda n: 100.0 * n / frames if frames else float("nan")  # noqa: E731
    return {"predicted_per_100": per100(pred_changes), "truth_per_100": per100(true_changes), "frames": frames}


TRACK_START_BINS = (0, 10, 30)  # frames since the track's first: its first third of a second, up to 1 s, later


def by_track_position(preds: list[TrackPrediction], threshold: float = 0.5, edges=TRACK_START_BINS) -> dict:
    """Walking and standing recall of the scored frames by their position in their track (frames
    since its first): how soon a new track's state is right. Bins ``[edges[i], edges[i+1])``, the
    last one open, named like "0-9" and "30+".

    >>> walker = TrackPrediction("a", np.arange(40), np.r_[np.zeros(10), np.ones(30)], np.ones(40, int), None, None)
    >>> out = by_track_position([walker])
    >>> out["0-9"]["walking_recall"], out["10-29"]["walking_recall"], out["30+"]["frames"]
    (0.0, 1.0, 10)
    """
    names = [f"{a}-{b - 1}" for a, b in zip(edges[:-1], edges[1:])] + [f"{edges[-1]}+"]
    out = {}
    for k, name in enumerate(names):
        p, y = [], []
        for pr in preds:
            pos = np.arange(len(pr.labels))
            keep = (pr.labels >= 0) & (pos >= edges[k]) & ((pos < edges[k + 1]) if k + 1 < len(edges) else True)
            p.append(pr.p_walking[keep])
            y.append(pr.labels[keep])
        p, y = np.concatenate(p) if p else np.zeros(0), np.concatenate(y) if y else np.zeros(0, int)
        row = {"frames": int(len(y))}
        for cls, key in ((1, "walking_recall"), (0, "standing_recall")):
            if (y == cls).any():
                row[key] = float(np.mean((p[y == cls] >= threshold) == bool(cls)))
        out[name] = row
    return out
