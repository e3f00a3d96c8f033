"""Pose-estimator output that is wrong in ways NumPy would swallow: ids, frame numbers, value types."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pedstate.errors import InputError
from pedstate.prediction.stream import tracks_by_id
from pedstate.tracks.alphapose import read_alphapose
from pedstate.tracks.openpose import read_openpose
from tests.helpers.files import alphapose_entry, person, write_frame


def write(tmp_path, entries):
    path = tmp_path / "video_0001.json"
    path.write_text(json.dumps(entries))
    return path


def tracked(frames_and_ids):
    """AlphaPose entries, two people side by side, with the given idx per entry."""
    out = []
    for frame, idx in frames_and_ids:
        e = alphapose_entry(frame=frame, idx=idx)
        if isinstance(idx, int) and idx % 2:
            e["box"] = [800, 195, 30, 180]
            e["keypoints"] = [v + 700 if k % 3 == 0 else v for k, v in enumerate(e["keypoints"])]
        out.append(e)
    return out


def test_idx_minus_one_everywhere_means_untracked_and_keeps_every_person(tmp_path):
    # Two people in each of 5 frames, every idx -1: they must stay two tracks, not one merged one.
    path = write(tmp_path, [dict(e, idx=-1) for e in tracked([(f, i) for f in range(5) for i in (0, 1)])])
    dets = read_alphapose(path)  # no ids: predict links them (before, all were one track "-1")
    assert len(dets) == 10 and all(d.track_id is None for d in dets)


def test_negative_idx_among_real_ids_is_named_or_skipped(tmp_path):
    entries = tracked([(f, i) for f in range(3) for i in (0, 1)])
    entries[3]["idx"] = -1
    path = write(tmp_path, entries)
    with pytest.raises(InputError, match="idx -1 among") as err:
        read_alphapose(path)
    assert err.value.entry == "detection 3"
    dets = read_alphapose(path, skips := {})
    assert len(dets) == 5 and skips == {"bad_detection": 1} and all(d.track_id >= 0 for d in dets)


@pytest.mark.parametrize("idx", ["3", True, 2.5, float("inf"), 1e30])
def test_idx_that_is_no_integer_is_named_not_relinked(tmp_path, idx):
    entries = tracked([(f, i) for f in range(3) for i in (0, 1)])
    entries[2]["idx"] = idx
    path = write(tmp_path, entries)  # json writes inf as Infinity, which Python's json reads back
    with pytest.raises(InputError, match="not an integer track id") as err:
        read_alphapose(path)
    assert err.value.entry == "detection 2" and err.value.path == str(path)
    dets = read_alphapose(path, skips := {})
    assert skips == {"bad_detection": 1} and all(d.track_id is not None for d in dets)  # the rest keep their ids


@pytest.mark.parametrize("image_id", [1e30, 10**30, -4, 3.5, float("inf"), "frame_1000000000000000000000.jpg"])
def test_image_id_that_is_no_frame_number_is_named(tmp_path, image_id):
    path = write(tmp_path, [alphapose_entry(), alphapose_entry(image_id=image_id)])
    with pytest.raises(InputError, match="not a frame number") as err:
        read_alphapose(path)
    assert err.value.entry == "detection 1"
    assert len(read_alphapose(path, skips := {})) == 1 and skips == {"bad_detection": 1}


def test_integral_float_image_id_is_its_frame(tmp_path):
    (det,) = read_alphapose(write(tmp_path, [alphapose_entry(image_id=12.0)]))
    assert det.frame == 12


@pytest.mark.parametrize("value", ["105.0", True, False, "x"])
def test_keypoints_as_strings_or_booleans_are_refused(tmp_path, value):
    bad = alphapose_entry()
    bad["keypoints"][4] = value
    path = write(tmp_path, [alphapose_entry(), bad])
    with pytest.raises(InputError, match="not a list of numbers") as err:
        read_alphapose(path)
    assert err.value.entry == "detection 1"
    assert len(read_alphapose(path, skips := {})) == 1 and skips == {"bad_detection": 1}


def test_duplicate_frames_of_one_track_fail_under_strict_and_are_counted_otherwise(tmp_path):
    entries = tracked([(0, 0), (1, 0), (1, 0), (2, 0)])
    entries[2]["score"] = 3.0  # the better of the two
    path = write(tmp_path, entries)
    with pytest.raises(InputError, match="two detections of one track in one frame") as err:
        tracks_by_id(read_alphapose(path), "clip", path=path)  # strict: skips None
    assert err.value.path == str(path) and err.value.entry == "track idx 0 frame 1"
    (track,) = tracks_by_id(read_alphapose(path), "clip", path=path, skips=(skips := {}))
    assert track.frames.tolist() == [0, 1, 2] and skips == {"duplicate_frame": 1}


@pytest.mark.parametrize("value", ["12.5", True])
def test_openpose_string_or_boolean_keypoint_names_the_file_and_is_skipped_when_not_strict(tmp_path, value):
    d = tmp_path / "video_0001"
    bad = person(25)
    bad["pose_keypoints_2d"][7] = value
    write_frame(d, 0, [person(25), bad])
    with pytest.raises(InputError, match="not a flat list of numbers") as err:
        read_openpose(d)
    assert err.value.path.endswith("video_0001_000000000000_keypoints.json") and err.value.entry == "person 1"
    dets = read_openpose(d, skips := {})
    assert len(dets) == 1 and skips == {"bad_person": 1} and np.isfinite(dets[0].keypoints).all()


@pytest.mark.parametrize("image_id,frame", [(12, 12), ("12", 12), ("000012.jpg", 12), ("frame_000012.png", 12),
                                            ("cam1/000012.jpg", 12), ("img12.jpeg", 12)])
def test_image_id_frame_rule(tmp_path, image_id, frame):
    """The frame is the number the image id is, or the one number in its file name."""
    (det,) = read_alphapose(write(tmp_path, [alphapose_entry(image_id=image_id)]))
    assert det.frame == frame


@pytest.mark.parametrize("image_id", ["000012_cam1.jpg", "cam1_000012.jpg", "video_0001_000012.jpg", "12-13.jpg"])
def test_image_id_with_several_numbers_is_ambiguous(tmp_path, image_id):
    """Not the last (or first) number silently: ``000012_cam1.jpg`` would make every frame frame 1."""
    path = write(tmp_path, [alphapose_entry(), alphapose_entry(image_id=image_id)])
    with pytest.raises(InputError, match="several numbers") as err:
        read_alphapose(path)
    assert err.value.entry == "detection 1" and image_id in err.value.problem
    assert len(read_alphapose(path, skips := {})) == 1 and skips == {"bad_detection": 1}


def test_a_negative_number_as_image_id_text_is_no_frame(tmp_path):
    with pytest.raises(InputError, match="not a frame number"):
        read_alphapose(write(tmp_path, [alphapose_entry(image_id="-4.jpg")]))
