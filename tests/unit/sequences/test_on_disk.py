"""The memory-mapped feature cache: same features as in RAM, keyed, atomic, self-repairing."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from pedstate.data import PoseDataModule
from pedstate.features import FeatureConfig
from pedstate.sequences import TrackFeatures
from pedstate.sequences.on_disk import cache_key, load_or_build
from pedstate.synthetic.workload import GaitTracks

CFG = FeatureConfig(groups=["position", "distance", "angle_dynamic", "box"])


class Counting(GaitTracks):
    loads = 0

    def load(self):
        Counting.loads += 1
        return super().load()


@pytest.fixture
def source():
    Counting.loads = 0
    return Counting(1500, 600, 400, seed=3)


def assert_same(cached: dict, expect: dict):
    assert list(cached) == list(expect)
    for subset in expect:
        assert [t.key for t in cached[subset]] == [t.key for t in expect[subset]]
        for a, b in zip(cached[subset], expect[subset]):
            assert isinstance(a.features["position"], np.memmap)
            for g in CFG.groups:
                np.testing.assert_array_equal(a.features[g], b.features[g])
                np.testing.assert_array_equal(a.flipped[g], b.flipped[g])
            np.testing.assert_array_equal(a.labels, b.labels)
            np.testing.assert_array_equal(a.frames, b.frames)
            np.testing.assert_array_equal(a.height, b.height)
            np.testing.assert_array_equal(a.occlusion, b.occlusion)


def test_cache_equals_features_in_ram_and_skips_the_source(tmp_path, source):
    expect = {k: TrackFeatures.many(v, CFG, flip=k == "train") for k, v in source.load().items()}
    first = load_or_build(tmp_path, source, CFG, flip={"train"})
    again = load_or_build(tmp_path, source, CFG, flip={"train"})
    assert Counting.loads == 2  # one for `expect`, one to build; the second call read the disk
    assert_same(first, expect)
    assert_same(again, expect)
    assert not any(p.name.startswith(".") for p in tmp_path.iterdir()), "temporary directory left behind"


def test_key_follows_source_and_features(source):
    keys = {cache_key(source, CFG), cache_key(Counting(1500, 600, 400, seed=4), CFG),
            cache_key(source, FeatureConfig(groups=["box"])), cache_key(source, FeatureConfig(conf_threshold=0.3))}
    assert len(keys) == 4
    assert cache_key(source, CFG) == cache_key(Counting(1500, 600, 400, seed=3), CFG)


@pytest.mark.parametrize("damage", ["truncate_group", "drop_meta", "bad_offsets", "half_written"])
def test_damaged_entry_is_detected_and_rebuilt(tmp_path, source, damage, caplog):
    expect = load_or_build(tmp_path, source, CFG, flip={"train"})
    expect = {k: [TrackFeatures(t.key, {g: np.array(x) for g, x in t.features.items()},
                                {g: np.array(x) for g, x in t.flipped.items()}, np.array(t.labels), np.array(t.frames),
                                np.array(t.height), np.array(t.occlusion))
                  for t in v] for k, v in expect.items()}  # fmt: skip
    entry = tmp_path / cache_key(source, CFG)
    if damage == "truncate_group":
        path = entry / "train" / "angle_dynamic.npy"
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    elif damage == "drop_meta":
        (entry / "meta.json").unlink()
    elif damage == "bad_offsets":
        np.save(entry / "val" / "offsets.npy", np.array([0, 5]))
    else:  # a writer killed mid-way: its own temporary directory, never the entry itself
        (tmp_path / f".{entry.name}.dead").mkdir()
        (entry / "test" / "labels.npy").unlink()
    with caplog.at_level(logging.WARNING):
        rebuilt = load_or_build(tmp_path, source, CFG, flip={"train"})
    assert "rebuilding" in caplog.text
    assert_same(rebuilt, expect)


def test_datamodule_batches_are_the_same_with_the_cache(tmp_path, source):
    batches = []
    for cache in (False, True):
        dm = PoseDataModule(source, CFG, feature_cache=cache, feature_cache_dir=str(tmp_path))
        dm.setup()
        train = next(iter(dm.train_dataloader()))
        val = next(iter(dm.val_dataloader()))
        batches.append((train, val, dm.counts["train"].tolist()))
    (a, av, ac), (b, bv, bc) = batches
    assert ac == bc
    for x, y in ((a, b), (av, bv)):
        assert x["labels"].equal(y["labels"]) and x["mask"].equal(y["mask"])
        for g in CFG.groups:
            assert x["features"][g].equal(y["features"][g]), g
