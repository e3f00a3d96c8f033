"""predict's settings and inputs checked before anything is read: linking settings by key, and
pose folders beside AlphaPose files said, not skipped without a word."""

from __future__ import annotations

import logging

import pytest

from pedstate.errors import InputError
from pedstate.prediction.inputs import find_clips
from pedstate.prediction.stream import predict_files
from pedstate.tracks.linking import check_linking, link_detections
from tests.helpers.files import config, people, person, write_alphapose, write_frame


@pytest.mark.parametrize("key,value", [
    ("max_gap", -1), ("max_gap", "abc"), ("max_gap", 2.5), ("max_gap", True), ("max_gap", None),
    ("min_similarity", 5), ("min_similarity", -0.1), ("min_similarity", "abc"), ("min_similarity", float("nan")),
    ("min_length", 0), ("min_length", "abc"), ("min_length", 1.5),
])
def test_a_linking_setting_out_of_range_is_named(key, value):
    settings = {"max_gap": 12, "min_similarity": 0.3, "min_length": 1, key: value}
    with pytest.raises(InputError) as err:
        check_linking(**settings)
    assert err.value.entry == key and repr(value) in err.value.problem
    with pytest.raises(InputError):
        link_detections([], **settings)


@pytest.mark.parametrize("settings", [{"max_gap": 0, "min_similarity": 0, "min_length": 1},
                                      {"max_gap": 12.0, "min_similarity": 1, "min_length": 3}])
def test_linking_settings_at_their_bounds_are_accepted(settings):
    check_linking(**settings)


def test_predict_names_a_bad_linking_setting_before_reading_anything(tmp_path):
    cfg = config(tmp_path / "no.ckpt", tmp_path / "no_poses", tmp_path / "preds.csv", max_gap=-1)
    with pytest.raises(InputError) as err:
        predict_files(cfg)
    assert err.value.entry == "max_gap" and not (tmp_path / "preds.csv").exists()


def test_pose_folders_beside_alphapose_files_are_said_not_read(tmp_path, caplog):
    write_alphapose(tmp_path / "clip_a.json", people())
    write_frame(tmp_path / "openpose_clip", 0, [person()])
    with caplog.at_level(logging.WARNING):
        clips = find_clips(tmp_path)
    assert [(c, fmt) for c, fmt, _ in clips] == [("clip_a", "alphapose")]
    assert "1 folder(s) of pose files" in caplog.text and "openpose_clip" in caplog.text


def test_alphapose_files_alone_say_nothing(tmp_path, caplog):
    write_alphapose(tmp_path / "clip_a.json", people())
    (tmp_path / "empty_folder").mkdir()
    with caplog.at_level(logging.WARNING):
        find_clips(tmp_path)
    assert caplog.text == ""
