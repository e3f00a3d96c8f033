"""JAAD annotations: the paper's frame counts, the parse cache, and bad input."""

from __future__ import annotations

import logging

import numpy as np
import pytest
from hydra import compose, initialize_config_dir
from hydra.utils import instantiate

from pedstate.cache import ArrayCache
from pedstate.data import JaadSource
from pedstate.data.sources import label_counts
from pedstate.errors import InputError
from pedstate.tracks.jaad import read_vehicle, read_video, read_videos
from tests.helpers.files import box, write_tree
from tests.helpers.tracks import ROOT


def test_paper_protocol_frame_counts(shared_jaad):
    """``experiment=jaad_paper`` itself, composed by Hydra as the command line composes it."""
    # the repository's cache: parsing JAAD cold takes ~10 s, so only the first run pays it
    cache = str(ROOT / ".cache" / "pedstate")
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose("train", overrides=["experiment=jaad_paper", f"data.root={shared_jaad}",
                                          f"paths.cache_dir={cache}"])
    source = instantiate(cfg.data)
    assert isinstance(source, JaadSource) and source.split == "high_visibility"
    data = source.load()
    standing, walking = label_counts(data["train"]) + label_counts(data["val"])
    assert (walking, standing) == (56950, 11007)
    assert tuple(label_counts(data["test"])[::-1]) == (43725, 6669)
    train_videos = {t.video for t in data["train"]}
    assert data["val"] and not train_videos & {t.video for t in data["val"]}
    assert all((t.ego >= 0).mean() > 0.99 for t in data["test"])  # vehicle state attached
    warm = instantiate(cfg.data).load()
    a, b = data["test"][5], warm["test"][5]
    assert a.key == b.key and np.array_equal(a.boxes, b.boxes) and np.array_equal(a.labels, b.labels)


def test_holdout_is_every_nth_sorted_video(tmp_path):
    videos = [f"video_{i:04d}" for i in range(1, 21)]
    root = write_tree(tmp_path / "J", videos, splits={"default": {"train": videos[::-1], "test": []}})
    subsets = JaadSource(str(root), subsets={"train": ["train"]}, holdout_every=5).videos()
    assert subsets["val"] == ["video_0005", "video_0010", "video_0015", "video_0020"]
    assert len(subsets["train"]) == 16 and not set(subsets["train"]) & set(subsets["val"])
    # holdout_fold k of N: the folds partition the train videos (N-fold cross-validation by video)
    folds = [JaadSource(str(root), subsets={"train": ["train"]}, holdout_every=5, holdout_fold=k).videos()
             for k in range(5)]
    assert folds[4] == subsets and folds[0]["val"] == ["video_0001", "video_0006", "video_0011", "video_0016"]
    assert sorted(v for f in folds for v in f["val"]) == videos
    assert all(sorted(f["train"] + f["val"]) == videos for f in folds)
    with pytest.raises(ValueError, match="holdout_fold must be in 0..data.holdout_every-1"):
        JaadSource(str(root), subsets={"train": ["train"]}, holdout_every=5, holdout_fold=5)


@pytest.mark.parametrize("holdout", [None, 5])
def test_train_fraction_keeps_a_nested_share_of_the_train_videos_only(tmp_path, holdout):
    videos = [f"video_{i:04d}" for i in range(1, 41)]
    root = write_tree(tmp_path / "J", videos, splits={"default": {"train": videos[:30], "test": videos[30:]}})
    subsets = {"train": ["train"], "test": ["test"]}
    full = JaadSource(str(root), subsets=subsets, holdout_every=holdout).videos()
    parts = {f: JaadSource(str(root), subsets=subsets, holdout_every=holdout, train_fraction=f).videos()
             for f in (0.1, 0.25, 0.5, 1.0)}
    assert parts[1.0] == full
    for f, part in parts.items():
        assert len(part["train"]) == max(1, round(f * len(full["train"])))
        assert set(part["train"]) <= set(full["train"])
        assert {k: v for k, v in part.items() if k != "train"} == {k: v for k, v in full.items() if k != "train"}
    assert set(parts[0.1]["train"]) < set(parts[0.25]["train"]) < set(parts[0.5]["train"])
    assert parts[0.5]["train"] != sorted(full["train"])[:len(parts[0.5]["train"])]  # a shuffle, not the first names
    cache = tmp_path / "cache"
    loaded = {f: JaadSource(str(root), subsets=subsets, holdout_every=holdout, train_fraction=f,
                            cache_dir=str(cache)).load() for f in (0.25, 1.0)}
    for f, data in loaded.items():
        assert {t.video for t in data["train"]} == set(parts[f]["train"])
    assert len(list((cache / "jaad").glob("*.npz"))) == 1  # one parse serves every share
    with pytest.raises(ValueError, match="train_fraction must be in"):
        JaadSource(str(root), train_fraction=0.0)


def test_ego_and_filters(tmp_path):
    root = write_tree(tmp_path / "J", boxes="".join(box(f, occlusion="full" if f == 2 else "none", h=50 if f == 3 else 100)
                                                    for f in range(10)))
    train = JaadSource(str(root), min_height=60).load()["train"]
    t = train[0]
    assert t.ego.tolist() == [2] * 5 + [0] * 3 + [-1] * 2  # moving_fast, stopped, past the file's end
    assert t.labels[2] == -1 and t.labels[3] == -1 and (t.labels[[0, 1, 4]] == 1).all()
    assert t.flipped().ego.tolist() == t.ego.tolist()


def test_cache_hit_edit_and_corruption(tmp_path, caplog):
    root = write_tree(tmp_path / "J")
    cache = tmp_path / "cache"
    videos = ["video_0001", "video_0002"]
    first, _ = read_videos(root, videos, cache_dir=cache, progress=False)
    (entry,) = cache.glob("*.npz")
    again, _ = read_videos(root, videos, cache_dir=cache, progress=False)
    assert [t.key for t in again] == [t.key for t in first] and not list(cache.glob(".*tmp"))
    entry.write_bytes(entry.read_bytes()[: entry.stat().st_size // 2])  # a half-written entry
    with caplog.at_level(logging.WARNING):
        rebuilt, _ = read_videos(root, videos, cache_dir=cache, progress=False)
    assert "unreadable" in caplog.text and np.array_equal(rebuilt[0].boxes, first[0].boxes)
    assert ArrayCache(cache).load(entry.stem) is not None  # rewritten whole
    xml = root / "annotations" / "video_0001.xml"
    xml.write_text(xml.read_text().replace('xtl="100"', 'xtl="90"'))
    edited, _ = read_videos(root, videos, cache_dir=cache, progress=False)
    assert edited[0].boxes[0, 0] == 90 and len(list(cache.glob("*.npz"))) == 2


def test_progress_line(tmp_path, capsys):
    read_videos(write_tree(tmp_path / "J"), ["video_0001", "video_0002"], progress=True)
    assert "[jaad] parsed 2/2 annotation files" in capsys.readouterr().err


@pytest.mark.parametrize("body, problem", [
    (box(0).replace('xtl="100"', 'xtl="140"'), "zero-size"),
    (box(0, action="running"), "unknown action 'running'"),
    (box(0).replace('frame="0"', 'frame="x"'), "numeric frame"),
])  # fmt: skip
def test_bad_boxes_name_file_and_entry(tmp_path, body, problem):
    root = write_tree(tmp_path / "J", boxes=body + box(1))
    path = root / "annotations" / "video_0001.xml"
    with pytest.raises(InputError, match=problem) as err:
        read_video(path)
    assert err.value.path == str(path) and "track 0" in err.value.entry
    if problem != "numeric frame":  # skippable with strict=false, and counted
        tracks, skipped = read_video(path, strict=False)
        assert sum(skipped.values()) == 1 and len(tracks) == 1


def test_malformed_xml_names_line(tmp_path):
    root = write_tree(tmp_path / "J")
    path = root / "annotations" / "video_0002.xml"
    path.write_text(path.read_text()[:300])
    with pytest.raises(InputError, match="malformed XML") as err:
        JaadSource(str(root)).load()
    assert err.value.path == str(path) and err.value.entry.startswith("line 1 column")


def test_unknown_vehicle_action(tmp_path):
    root = write_tree(tmp_path / "J")
    (root / "annotations_vehicle" / "video_0001_vehicle.xml").write_text('<vehicle_info><frame action="flying" id="0" /></vehicle_info>')
    with pytest.raises(InputError, match="unknown vehicle action 'flying'"):
        read_vehicle(root, "video_0001")
    assert read_vehicle(root, "video_0001", strict=False).tolist() == [-1]


def test_missing_split_file_and_missing_video(tmp_path, caplog):
    root = write_tree(tmp_path / "J")
    with pytest.raises(InputError, match="split file not found") as err:
        JaadSource(str(root), split="high_visibility").load()
    assert "high_visibility" in err.value.path
    (root / "annotations" / "video_0002.xml").unlink()
    with pytest.raises(InputError, match="no annotations/<video>.xml") as err:
        JaadSource(str(root)).load()
    assert "video_0002" in err.value.entry
    with caplog.at_level(logging.WARNING):
        data = JaadSource(str(root), strict=False).load()
    assert "skipping 1 video" in caplog.text and [t.video for t in data["train"]] == ["video_0001"]
