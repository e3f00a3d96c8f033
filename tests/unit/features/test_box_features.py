"""Box features: causal, finite, the online stream equal to the batch, gait energy meaningful."""

from __future__ import annotations

import numpy as np
import pytest

from pedstate.features import FeatureConfig, extract, group_dims
from pedstate.features.box import DIM, BoxStream, box_features
from tests.helpers.tracks import make_track


def random_boxes(T: int, seed: int, walking: bool = True) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    t = np.arange(T)
    h = 80 * np.exp(np.cumsum(rng.normal(0.005, 0.01, T)))
    w = 0.4 * h * (1 + (0.15 if walking else 0.0) * np.sin(2 * np.pi * t / rng.uniform(12, 30))) + rng.normal(0, 0.5, T)
    cx = 900 + np.cumsum(rng.normal(1.5 if walking else 0, 1, T))
    cy = 600 + rng.normal(0, 0.5, T)
    boxes = np.column_stack([cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2]).astype(np.float32)
    return boxes, rng.integers(-1, 5, T)


@pytest.mark.parametrize("T, seed", [(1, 0), (7, 1), (40, 2), (300, 3)])
def test_causal_and_finite(T, seed):
    boxes, ego = random_boxes(T, seed)
    f = box_features(boxes, ego)
    assert f.shape == (T, DIM) and np.isfinite(f).all()
    cut = T // 2 + 1
    changed = boxes.copy()
    changed[cut:] += 37.0  # the future must not matter
    assert np.array_equal(box_features(changed, ego)[:cut], f[:cut])


def test_degenerate_boxes_stay_finite():
    boxes = np.array([[5, 5, 5, 5], [5, 5, 5.5, 5], [0, 0, 1e4, 1e-3]] * 5, np.float32)
    assert np.isfinite(box_features(boxes)).all()


def test_stream_equals_batch_with_slots_restarts_and_ego():
    """Three tracks of different lengths share a stream; one slot is reused by a new track."""
    tracks = [random_boxes(T, s) for T, s in ((50, 0), (35, 1), (20, 2), (25, 3))]
    starts = [0, 5, 12, 32]  # the 4th track takes over slot 2 after the 3rd ends at 32
    slots = [0, 1, 2, 2]
    stream = BoxStream(2)
    stream.resize(3)
    out = [np.zeros((len(b), DIM), np.float32) for b, _ in tracks]
    for frame in range(60):
        live = [i for i, s in enumerate(starts) if s <= frame < s + len(tracks[i][0])]
        if not live:
            continue
        rows = stream.step(np.stack([tracks[i][0][frame - starts[i]] for i in live]),
                           np.array([frame == starts[i] for i in live]), slots=np.array([slots[i] for i in live]),
                           ego=np.array([tracks[i][1][frame - starts[i]] for i in live]))
        for r, i in zip(rows, live):
            out[i][frame - starts[i]] = r
    for (boxes, ego), got in zip(tracks, out):
        np.testing.assert_allclose(got, box_features(boxes, ego), rtol=1e-5, atol=1e-5)


def test_image_width_sets_the_expansion_centre():
    boxes, _ = random_boxes(60, 4)
    s = BoxStream(1, image_width=1280.0)
    rows = np.concatenate([s.step(b[None], np.array([i == 0])) for i, b in enumerate(boxes)])
    np.testing.assert_allclose(rows, box_features(boxes, image_width=1280.0), rtol=1e-5, atol=1e-5)
    assert not np.allclose(box_features(boxes, image_width=1280.0), box_features(boxes))


def test_gait_energy_higher_when_width_oscillates():
    walk, _ = random_boxes(200, 5, walking=True)
    stand, _ = random_boxes(200, 5, walking=False)
    gait = slice(29, 44)  # the 15 log band energies
    assert box_features(walk)[100:, gait].mean() > box_features(stand)[100:, gait].mean() + 0.5


def test_box_group_in_extract_uses_ego():
    cfg = FeatureConfig(groups=["box"])
    track = make_track(60)
    track.ego[:] = 2
    feats = extract(track, cfg)["box"]
    assert feats.shape == (60, group_dims(cfg)["box"]) and (feats[:, 2] == 1).all()  # one-hot moving_fast
    np.testing.assert_array_equal(extract(track.flipped(), cfg)["box"][:, :6], feats[:, :6])


def test_aspect_spread_and_image_side():
    walk, _ = random_boxes(200, 6, walking=True)
    stand, _ = random_boxes(200, 6, walking=False)
    std = slice(50, 54)  # std of w / h over 8, 16, 32, 64 frames
    assert (box_features(walk)[100:, std].mean(0) > 2 * box_features(stand)[100:, std].mean(0)).all()
    side = walk.copy()
    side[:, [0, 2]] += 1920 - side[:, 2:3]  # flush with the right image side
    f, g = box_features(walk), box_features(side)
    assert (f[:, 54] > 0.5).all() and (g[:, 54] == 0).all()  # margin / h, clipped to 1
    assert (f[:, 55] == 0).all() and (g[:, 55] == 1).all()  # fraction of the last 16 frames at the side
