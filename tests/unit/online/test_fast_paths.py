"""The fast paths compute what the straightforward ones do."""

from __future__ import annotations

import numpy as np
import pytest

from pedstate.features import FeatureConfig, extract
from pedstate.features.groups import extract_many
from pedstate.features.pose import wrap
from pedstate.features.reference import per_frame_extract
from pedstate.sequences import TrackFeatures
from pedstate.synthetic.workload import gait_tracks
from tests.helpers.tracks import make_track

CONFIGS = [FeatureConfig(), FeatureConfig(groups=["position", "distance", "angle", "angle_dynamic", "box"]),
           FeatureConfig(groups=["distance", "angle"], dynamic=False),
           FeatureConfig(groups=["angle_dynamic", "box"], conf_threshold=0.6),
           FeatureConfig(groups=["relative_distance", "scale", "relative"]),
           FeatureConfig(groups=["drift", "angle"]),
           FeatureConfig(groups=["age", "distance", "scale"])]  # fmt: skip


def tracks():
    out = gait_tracks(3000, seed=5)[:12] + [make_track(T=1), make_track(T=2, walking=False)]
    out.insert(3, make_track(T=0))  # an empty track between others
    return out


@pytest.mark.parametrize("cfg", CONFIGS, ids=lambda c: "+".join(c.groups) + ("" if c.dynamic else "-static"))
@pytest.mark.parametrize("block", [1, 300, 4096])
def test_batched_extraction_is_bitwise_per_track_extraction(cfg, block):
    ts = tracks()
    for t, many in zip(ts, extract_many(ts, cfg, block=block), strict=True):
        one = extract(t, cfg)
        assert list(one) == list(many) == cfg.groups
        for g in one:
            assert many[g].dtype == np.float32 and many[g].shape == (len(t), one[g].shape[1])
            np.testing.assert_array_equal(many[g], one[g], err_msg=g)


@pytest.mark.parametrize("cfg", CONFIGS[:1] + CONFIGS[2:3], ids=["all", "static"])
@pytest.mark.parametrize("seed", [0, 1])
def test_vectorised_matches_per_frame_reference(cfg, seed):
    for t in gait_tracks(1500, seed=seed)[:6]:
        fast, ref = extract(t, cfg), per_frame_extract(t, cfg)
        for g in fast:
            np.testing.assert_allclose(fast[g], ref[g], atol=2e-4, err_msg=g)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_wrap_is_bitwise_the_modulo_definition(dtype):
    p, tp = dtype(np.pi), dtype(2 * np.pi)
    edges = np.array([0, p, -p, tp, -tp, 3 * p, -3 * p, 2 * tp - np.finfo(dtype).eps, -2 * tp, 1e-30, 5e3, -5e3], dtype)
    x = np.concatenate([edges, np.random.default_rng(0).uniform(-3 * tp, 3 * tp, 20_000).astype(dtype)])
    for a in (x, x[np.abs(x) < tp]):  # the fast path and the fmod fallback
        expect = (a + np.pi) % (2 * np.pi) - np.pi
        got = wrap(a)
        assert got.dtype == expect.dtype
        np.testing.assert_array_equal(got, expect)
        np.testing.assert_array_equal(np.signbit(got), np.signbit(expect))


def test_track_features_many_equals_of():
    ts, cfg = tracks(), FeatureConfig()
    for t, m in zip(ts, TrackFeatures.many(ts, cfg, flip=True)):
        o = TrackFeatures.of(t, cfg, flip=True)
        assert o.key == m.key
        for g in cfg.groups:
            np.testing.assert_array_equal(o.features[g], m.features[g])
            np.testing.assert_array_equal(o.flipped[g], m.flipped[g])
        np.testing.assert_array_equal(o.labels, m.labels)


def test_feature_bench_reports_a_speedup():
    from pedstate.bench import features

    rows = features.run(quick=True)
    assert [r["case"].split(":")[0] for r in rows] == ["features"] * 3
    assert rows[0]["frames"] >= 20_000 and isinstance(rows[0]["met"], bool)
    assert rows[-1]["speedup_of_vectorised"] > 3  # a per-frame Python loop is far slower
