"""predict's clips (``prediction.stream.predict_clips``) beside the labels: per frame p_walking,
and per track what the protocol and the viewer score."""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from pedstate.metrics.track_metrics import TrackPrediction
from pedstate.prediction.stream import ClipPrediction
from pedstate.tracks.labels import Key
from pedstate.view.track import TrackView


def probabilities(predictions) -> dict[Key, float]:
    """{(clip, track, frame): p_walking} of every predicted frame."""
    out: dict[Key, float] = {}
    for pred in predictions:
        for t, p in zip(pred.tracks, pred.p_walking):
            out.update(zip([(pred.clip, t.track_id, int(f)) for f in t.frames], p.astype(np.float64)))
    return out


def scored_tracks(predictions: list[ClipPrediction], labels: dict[Key, int]):
    """(the protocol's tracks, {clip: the viewer's tracks}): every predicted track with its labels
    (-1 where a frame has none)."""
    preds, views = [], defaultdict(list)
    for pred in predictions:
        for t, p, walking in zip(pred.tracks, pred.p_walking, pred.walking):
            y = np.array([labels.get((pred.clip, t.track_id, int(f)), -1) for f in t.frames], np.int64)
            views[pred.clip].append(TrackView(t.track_id, t.frames, t.keypoints, p.astype(np.float64), walking, y))
            preds.append(TrackPrediction(f"{pred.clip}/{t.track_id}", t.frames, p.astype(np.float64), y, t.heights,
                                         None))
    return preds, views
