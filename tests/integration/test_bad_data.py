"""Data that would train or score silently wrong: split files that repeat or overlap, pose groups
without poses, poses of unannotated videos, and a feature cache gone stale or damaged."""

from __future__ import annotations

import json
import logging
import os

import numpy as np
import pytest

from pedstate.data import JaadSource
from pedstate.data.sources import check_poses_for
from pedstate.errors import InputError
from pedstate.features import FeatureConfig
from pedstate.sequences.on_disk import cache_key, load_or_build
from tests.helpers.cli import TINY, run_cli
from tests.helpers.files import alphapose_entry, write_tree

VIDEOS = ("video_0001", "video_0002", "video_0003", "video_0004")


def tree(tmp_path, train, val, test):
    return write_tree(tmp_path / "J", videos=VIDEOS, splits={"default": {"train": train, "val": val, "test": test}})


def test_video_listed_twice_in_a_subset_names_the_split_files(tmp_path):
    root = tree(tmp_path, ["video_0001", "video_0002"], ["video_0002"], ["video_0003"])
    src = JaadSource(str(root), subsets={"train": ["train", "val"], "test": ["test"]})
    with pytest.raises(InputError, match="video listed twice") as err:
        src.load()
    assert "default/train.txt, default/val.txt" in err.value.entry and "video_0002" in err.value.entry


def test_video_in_two_subsets_is_an_error(tmp_path):
    root = tree(tmp_path, ["video_0001"], ["video_0002"], ["video_0002", "video_0003"])
    with pytest.raises(InputError, match=r"listed in subset val \(default/val.txt\) and in test \(default/test.txt\)"):
        JaadSource(str(root)).load()


def test_disjoint_subsets_load(tmp_path):
    root = tree(tmp_path, ["video_0001", "video_0002"], ["video_0003"], ["video_0004"])
    assert {k: len(v) for k, v in JaadSource(str(root)).load().items()} == {"train": 2, "val": 1, "test": 1}


def test_pose_groups_without_poses_are_refused_and_box_alone_is_not(tmp_path):
    src = JaadSource(str(tree(tmp_path, ["video_0001"], [], ["video_0002"])))
    with pytest.raises(InputError, match=r"data.poses: not set, but features \['position', 'angle'\]"):
        check_poses_for(src, FeatureConfig(groups=["position", "angle", "box"]))
    check_poses_for(src, FeatureConfig(groups=["box"]))


def test_pose_groups_without_poses_exit_2_in_train(tmp_path):
    root = tree(tmp_path, ["video_0001"], [], ["video_0002"])
    proc = run_cli("pedstate.train", "data=jaad", f"data.root={root}", *TINY[1:], f"hydra.run.dir={tmp_path / 'run'}",
                   cache=tmp_path / "cache", check=False)
    assert proc.returncode == 2 and "data.poses" in proc.stderr and "features=box" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_poses_for_a_video_without_annotations_exit_2(tmp_path):
    root = tree(tmp_path, ["video_0001"], [], ["video_0002"])
    poses = tmp_path / "poses"
    poses.mkdir()
    for v in ("video_0001", "video_0002", "video_0999"):  # video_0999 has no annotation file
        (poses / f"{v}.json").write_text(json.dumps([alphapose_entry(frame=1)]))
    with pytest.raises(InputError, match="1 pose video") as err:
        JaadSource(str(root), poses=str(poses)).load()
    assert err.value.path.endswith("video_0999.json")
    proc = run_cli("pedstate.train", "data=jaad", f"data.root={root}", f"data.poses={poses}", *TINY[1:],
                   f"hydra.run.dir={tmp_path / 'run'}", cache=tmp_path / "cache", check=False)
    assert proc.returncode == 2 and "video_0999.json" in proc.stderr and "Traceback" not in proc.stderr
    JaadSource(str(root), poses=str(poses), strict=False).load()  # strict=false: logged and ignored


# --- the feature cache: keyed by what it derives from, checked before reuse ------------------


BOX = FeatureConfig(groups=["box"])


def labels(tracks):
    return {k: np.concatenate([np.asarray(t.labels) for t in v]).tolist() for k, v in tracks.items()}


def test_feature_cache_follows_an_edited_annotation(tmp_path):
    root = tree(tmp_path, ["video_0001"], [], ["video_0002"])
    src = JaadSource(str(root), subsets={"train": ["train"], "test": ["test"]})
    first = labels(load_or_build(tmp_path / "f", src, BOX, flip=set()))
    assert 1 in first["test"]
    xml = root / "annotations" / "video_0002.xml"
    xml.write_text(xml.read_text().replace(">walking<", ">standing<"))  # every box relabelled standing
    st = xml.stat()
    os.utime(xml, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))  # a later mtime even on a coarse clock
    again = labels(load_or_build(tmp_path / "f", JaadSource(str(root), subsets={"train": ["train"], "test": ["test"]}),
                                 BOX, flip=set()))
    assert again["train"] == first["train"] and set(again["test"]) == {0}


def test_feature_cache_with_a_nan_of_the_right_size_is_rebuilt(tmp_path, caplog):
    root = tree(tmp_path, ["video_0001"], [], ["video_0002"])
    src = JaadSource(str(root), subsets={"train": ["train"], "test": ["test"]})
    built = load_or_build(tmp_path / "f", src, BOX, flip=set())
    expect = np.array(built["test"][0].features["box"])
    path = tmp_path / "f" / cache_key(src, BOX) / "test" / "box.npy"
    arr = np.load(path)
    arr[3, 2] = np.nan
    np.save(path, arr)  # same size and layout: only the value check can tell
    with caplog.at_level(logging.WARNING):
        rebuilt = load_or_build(tmp_path / "f", src, BOX, flip=set())
    assert "non-finite" in caplog.text and "rebuilding" in caplog.text
    np.testing.assert_array_equal(rebuilt["test"][0].features["box"], expect)
