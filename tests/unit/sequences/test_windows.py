"""Windows, balancing and batching."""

from __future__ import annotations

import numpy as np
import pytest

from pedstate.features import FeatureConfig
from pedstate.sequences import TrackFeatures, WindowDataset, collate, cut_windows
from tests.helpers.tracks import make_track


@pytest.mark.parametrize("lengths", [[10, 29, 30, 64, 65, 200, 1000], [31] * 5, [500]])
@pytest.mark.parametrize("seed", [0, 1])
def test_windows_cover_tracks_within_bounds(lengths, seed):
    windows = cut_windows(np.array(lengths), 64, 30, np.random.default_rng(seed))
    for i, s, n in windows:
        assert 30 <= n <= 64 and 0 <= s and s + n <= lengths[i]
    assert {i for i, _, _ in windows} == {i for i, L in enumerate(lengths) if L >= 30}
    for i in {i for i, _, _ in windows}:  # no overlaps, and at most one window's worth uncovered
        spans = sorted((s, s + n) for j, s, n in windows if j == i)
        assert all(a[1] <= b[0] for a, b in zip(spans, spans[1:]))
        assert lengths[i] - sum(e - s for s, e in spans) < 2 * 30 + 64


def test_subsampling_balances_classes():
    cfg = FeatureConfig(groups=["position"])
    tracks = [TrackFeatures.of(make_track(T=200, walking=i % 5 != 0, seed=i), cfg) for i in range(30)]
    ds = WindowDataset(tracks, balance=True, seed=0)
    labels = np.concatenate([ds[i][1] for i in range(len(ds))])
    assert 0.35 < (labels == 1).mean() < 0.65
    unbalanced = WindowDataset(tracks, balance=False, seed=0)
    assert len(unbalanced) > len(ds)


def test_flip_draws_mirrored_features():
    cfg = FeatureConfig(groups=["position"])
    tf = TrackFeatures.of(make_track(T=64), cfg)
    ds = WindowDataset([tf] * 40, flip=True, balance=False, seed=3)
    flipped = [np.allclose(ds[i][0]["position"], tf.flipped["position"]) for i in range(len(ds))]
    assert 0 < sum(flipped) < len(ds)


def test_collate_pads_and_masks():
    items = [({"g": np.ones((n, 3), np.float32)}, np.ones(n, np.int64)) for n in (5, 2)]
    batch = collate(items)
    assert batch["features"]["g"].shape == (2, 5, 3)
    assert batch["mask"].sum().item() == 7
    assert (batch["labels"][1, 2:] == -1).all()
    assert (batch["features"]["g"][1, 2:] == 0).all()


@pytest.mark.parametrize("lengths", [[30, 64, 65, 93, 94, 200, 1000], [500] * 4])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_windows_from_start_begin_every_track(lengths, seed):
    windows = cut_windows(np.array(lengths), 64, 30, np.random.default_rng(seed), from_start=True)
    assert {i for i, s, _ in windows if s == 0} == set(range(len(lengths)))
    for i, s, n in windows:
        assert 30 <= n <= 64 and s + n <= lengths[i]
    # without it, a track's first frames are often in no window
    starts = [s for seed in range(20) for _, s, _ in cut_windows(np.array([500]), 64, 30, np.random.default_rng(seed))]
    assert starts.count(0) < 20


def test_reshaped_copies_are_drawn_beside_the_track():
    from pedstate.sequences.body_shape import BodyShape

    cfg = FeatureConfig(groups=["distance"])
    tf = TrackFeatures.many([make_track(T=64)], cfg, body_shape=BodyShape(copies=2), seed=0)[0]
    assert len(tf.reshaped) == 2 and not np.allclose(tf.reshaped[0]["distance"], tf.features["distance"])
    ds = WindowDataset([tf] * 60, flip=True, balance=False, seed=3)
    drawn = [next((k for k, f in enumerate([tf.features, tf.flipped, *tf.reshaped])
                   if np.array_equal(ds[i][0]["distance"], f["distance"])), None) for i in range(len(ds))]
    assert None not in drawn and set(drawn) == {0, 1, 2, 3}
