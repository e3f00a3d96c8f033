"""Training windows cut from tracks, flip and body-shape augmentation, and class balancing."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch

from pedstate.features import FeatureConfig
from pedstate.features.groups import extract_many
from pedstate.sequences.body_shape import BodyShape
from pedstate.tracks.track import STANDING, WALKING, Track


@dataclass
class TrackFeatures:
    """A track's features, its mirror image's features, labels and frames; box height and
    occlusion per frame ride along so that scores can be sliced by them. ``reshaped``: the
    features of copies with another apparent build (``BodyShape``), for training."""

    key: str
    features: dict[str, np.ndarray]
    flipped: dict[str, np.ndarray]
    labels: np.ndarray
    frames: np.ndarray
    height: np.ndarray | None = None  # box height, pixels
    occlusion: np.ndarray | None = None  # 0 none, 1 part, 2 full
    reshaped: list[dict[str, np.ndarray]] = field(default_factory=list)

    @classmethod
    def of(cls, track: Track, cfg: FeatureConfig, flip: bool = True) -> TrackFeatures:
        return cls.many([track], cfg, flip)[0]

    @classmethod
    def many(cls, tracks: list[Track], cfg: FeatureConfig, flip: bool = True, body_shape: BodyShape | None = None,
             seed: int = 0) -> list[TrackFeatures]:
        """``of`` for a whole subset, extracted in cache-sized blocks of tracks (much faster);
        with ``body_shape``, also ``body_shape.copies`` reshaped copies of each track (each
        mirrored at random where ``flip``)."""
        feats = extract_many(tracks, cfg)
        flipped = extract_many([t.flipped() for t in tracks], cfg) if flip else feats
        copies = []
        if body_shape is not None:
            rng = np.random.default_rng([seed, 7])
            for _ in range(body_shape.copies):
                copies.append(extract_many([body_shape(t.flipped() if flip and rng.random() < 0.5 else t, rng)
                                            for t in tracks], cfg))
        return [cls(t.key, f, ff, t.labels.astype(np.int64), t.frames, t.heights, t.occlusion,
                    [c[i] for c in copies]) for i, (t, f, ff) in enumerate(zip(tracks, feats, flipped))]

    def __len__(self) -> int:
        return len(self.labels)


def cut_windows(lengths: np.ndarray, max_len: int, min_len: int, rng: np.random.Generator, from_start: bool = False):
    """(track, start, length) windows: each track tiled from a random offset, pieces < min_len dropped.

    ``from_start``: the offset is at least ``min_len``, so every track's first frames begin a
    window, and the first second of a track is learned as much as any other.
    """
    out = []
    for i, L in enumerate(lengths):
        if L < min_len:
            continue
        low = min_len if from_start else 0
        offset = int(rng.integers(low, max_len)) if L > max_len and low < max_len else 0
        bounds = sorted({0, *range(offset, L, max_len), L})
        out += [(i, s, e - s) for s, e in zip(bounds[:-1], bounds[1:]) if e - s >= min_len]
    return out


def balance_windows(windows, labels: list[np.ndarray], rng: np.random.Generator):
    """Sub-sample windows of the over-represented class until both classes have equal frames.

    A window's class is the majority of its labelled frames; the minority class's windows
    and mixed windows are all kept.
    """
    counts = np.array([[np.sum(labels[i][s : s + n] == c) for c in (STANDING, WALKING)]
                       for i, s, n in windows]).reshape(-1, 2)
    totals = counts.sum(0)
    if totals.min() == 0:
        return windows
    major = int(np.argmax(totals))
    pure = counts[:, 1 - major] == 0
    excess = totals[major] - totals[1 - major]
    pure_frames = counts[pure, major].sum()
    keep_p = 1.0 - min(1.0, excess / max(pure_frames, 1))
    keep = ~pure | (rng.random(len(windows)) < keep_p)
    return [w for w, k in zip(windows, keep) if k]


class WindowDataset(torch.utils.data.Dataset):
    """One epoch of training windows; a new instance per epoch draws new offsets and flips."""

    def __init__(self, tracks: list[TrackFeatures], max_len: int = 64, min_len: int = 30,
                 flip: bool = True, balance: bool = True, seed: int = 0, from_start: bool = False):
        rng = np.random.default_rng(seed)
        self.tracks = tracks
        windows = cut_windows(np.array([len(t) for t in tracks]), max_len, min_len, rng, from_start)
        if balance:
            windows = balance_windows(windows, [t.labels for t in tracks], rng)
        self.windows = windows
        self.flips = rng.random(len(windows)) < 0.5 if flip else np.zeros(len(windows), bool)
        # 0: the track as it is (or mirrored); k > 0: its k-th reshaped copy
        copies = min((len(t.reshaped) for t in tracks), default=0)
        self.copy = rng.integers(0, copies + 1, len(windows)) if copies else np.zeros(len(windows), int)

    def __len__(self) -> int:
        return len(self.windows)

    def __getitem__(self, i: int):
        t, s, n = self.windows[i]
        tr = self.tracks[t]
        feats = tr.reshaped[self.copy[i] - 1] if self.copy[i] else tr.flipped if self.flips[i] else tr.features
        return {g: x[s : s + n] for g, x in feats.items()}, tr.labels[s : s + n]


class TrackDataset(torch.utils.data.Dataset):
    """Whole tracks, for validation, testing and prediction: every frame exactly once."""

    def __init__(self, tracks: list[TrackFeatures]):
        self.tracks = tracks

    def __len__(self) -> int:
        return len(self.tracks)

    def __getitem__(self, i: int):
        return self.tracks[i].features, self.tracks[i].labels
