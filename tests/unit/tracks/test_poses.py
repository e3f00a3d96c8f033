"""Pose inputs: OpenPose (real sample), AlphaPose, COCO results; matching and linking."""

from __future__ import annotations

import json
import logging

import numpy as np
import pytest

from pedstate.data import JaadSource
from pedstate.errors import InputError
from pedstate.tracks.alphapose import read_alphapose
from pedstate.tracks.coco import read_coco
from pedstate.tracks.detections import Detection, box_of, sanitize_keypoints
from pedstate.tracks.jaad import read_videos
from pedstate.tracks.keypoints import J
from pedstate.tracks.linking import link_detections
from pedstate.tracks.matching import attach_poses
from pedstate.tracks.openpose import BODY_25, COCO_18, read_openpose
from tests.helpers.files import alphapose_entry, person, write_frame, write_tree
from tests.helpers.tracks import SHARED

SAMPLE = SHARED / "JAAD_openpose_sample"
# The OpenPose names of the COCO-17 joints, in COCO-17 order, from OpenPose's documentation.
BODY_25_NAMES = ["Nose", "Neck", "RShoulder", "RElbow", "RWrist", "LShoulder", "LElbow", "LWrist", "MidHip", "RHip",
                 "RKnee", "RAnkle", "LHip", "LKnee", "LAnkle", "REye", "LEye", "REar", "LEar"] + ["foot"] * 6
COCO_18_NAMES = ["Nose", "Neck", "RShoulder", "RElbow", "RWrist", "LShoulder", "LElbow", "LWrist", "RHip", "RKnee",
                 "RAnkle", "LHip", "LKnee", "LAnkle", "REye", "LEye", "REar", "LEar"]


def coco_name(openpose: str) -> str:
    side = {"L": "l_", "R": "r_"}.get(openpose[0], "")
    part = openpose[1:].lower() if side else openpose.lower()
    return side + {"shoulder": "shoulder", "elbow": "elbow", "wrist": "wrist", "hip": "hip", "knee": "knee",
                   "ankle": "ankle", "eye": "eye", "ear": "ear"}.get(part, part)


@pytest.mark.parametrize("table, names", [(BODY_25, BODY_25_NAMES), (COCO_18, COCO_18_NAMES)])
def test_openpose_maps_to_coco17_by_name(table, names, tmp_path):
    for i, src in enumerate(table):
        assert coco_name(names[src]) == list(J)[i]
    values = np.array([[10.0 * k, 5.0 * k, 0.9] for k in range(len(names))])
    (tmp_path / "v").mkdir()
    (tmp_path / "v" / "v_000000000007_keypoints.json").write_text(json.dumps({"people": [{"pose_keypoints_2d": values.ravel().tolist()}]}))
    (det,) = read_openpose(tmp_path / "v")
    assert det.frame == 7 and det.keypoints[J["l_ankle"], 0] == 10.0 * names.index("LAnkle")






def test_openpose_bad_input(tmp_path):
    d = tmp_path / "video_0001"
    write_frame(d, 0, [person(25, nan=True), person(18), person(2), {"pose_keypoints_2d": []}])
    dets = read_openpose(d, skips := {})
    assert len(dets) == 2 and skips == {"bad_person": 2}  # no keypoints; 2 joints is neither layout
    assert dets[0].keypoints[J["nose"], 2] == 0 and np.isfinite(dets[0].keypoints).all()  # NaN -> missing
    with pytest.raises(InputError, match="neither BODY_25") as err:
        read_openpose(d)
    assert "person 2" in err.value.entry
    (d / "video_0001_000000000001_keypoints.json").write_text('{"people": [')
    with pytest.raises(InputError, match="malformed JSON") as err:
        read_openpose(d, {})
    assert err.value.path.endswith("000000000001_keypoints.json") and err.value.entry.startswith("line 1")


def test_openpose_sample_matches_jaad_tracks(shared_jaad):
    if not SAMPLE.is_dir():
        pytest.skip("../shared/JAAD_openpose_sample is not present")
    videos = ["video_0054", "video_0066", "video_0067"]
    tracks, _ = read_videos(shared_jaad, videos, progress=False)
    covered = matched = 0
    for video in videos:
        dets = read_openpose(SAMPLE / video)
        assert dets and all(d.keypoints.shape == (17, 3) for d in dets)
        frames = np.unique([d.frame for d in dets])
        mine = [t for t in tracks if t.video == video]
        stats = attach_poses(mine, dets, min_iou=0.3)
        covered += sum(int(np.isin(t.frames, frames).sum()) for t in mine)
        matched += stats["matched"]
        assert stats["matched"] + stats["missing"] == stats["frames"]
        assert all(t.keypoints[t.pose_mask, :, 2].max() > 0.3 for t in mine if t.pose_mask.any())
    # annotated track frames inside the sample's frames that got an OpenPose person by box overlap
    assert matched / covered > 0.6


def test_source_with_openpose_dir_logs_stats_and_surplus(shared_jaad, caplog, tmp_path):
    if not SAMPLE.is_dir():
        pytest.skip("../shared/JAAD_openpose_sample is not present")
    root = write_tree(tmp_path / "J", videos=("video_0054",), splits={"s": {"train": ["video_0054"]}})
    with pytest.raises(InputError, match="2 pose video\\(s\\) have no annotations/<video>.xml"):  # strict
        JaadSource(str(root), split="s", subsets={"train": ["train"]}, poses=str(SAMPLE), pose_format="openpose").load()
    with caplog.at_level(logging.INFO):
        JaadSource(str(root), split="s", subsets={"train": ["train"]}, poses=str(SAMPLE), pose_format="openpose",
                   strict=False).load()
    assert "ignoring 2 pose video(s) with no annotation file" in caplog.text
    assert "poses (openpose):" in caplog.text and "frames matched" in caplog.text




@pytest.mark.parametrize("bad, problem", [
    ({"keypoints": [1.0] * 50}, "expected 51 keypoint values"),
    ({"box": [95, 195, 0, 180]}, "zero-size"),
    ({"image_id": "frame.jpg"}, "no frame number"),
    ({"keypoints": None}, "not a list of numbers"),
])  # fmt: skip
def test_alphapose_bad_detections(tmp_path, bad, problem):
    path = tmp_path / "video_0001.json"
    path.write_text(json.dumps([alphapose_entry(), alphapose_entry(**bad)]))
    with pytest.raises(InputError, match=problem) as err:
        read_alphapose(path)
    assert err.value.entry == "detection 1" and err.value.path == str(path)
    dets = read_alphapose(path, skips := {})
    assert len(dets) == 1 and skips == {"bad_detection": 1} and dets[0].track_id == 4 and dets[0].frame == 3


def test_alphapose_whole_file_conversion_equals_the_per_entry_path(tmp_path):
    entries = [alphapose_entry(frame=f) for f in (3, 3, 4, 9)]
    entries[1]["keypoints"][3] = float("nan")  # a missing joint
    entries[2]["keypoints"][5] = 1.7  # confidence above 1: clipped
    entries[3]["keypoints"][6] = 1e9  # beyond any image: clipped
    path = tmp_path / "video_0001.json"
    path.write_text(json.dumps(entries))
    dets = read_alphapose(path)
    assert [d.frame for d in dets] == [3, 3, 4, 9]
    for d, e in zip(dets, entries):
        np.testing.assert_array_equal(d.keypoints, sanitize_keypoints(e["keypoints"], path, "x"))
        np.testing.assert_array_equal(d.box, box_of(e["box"], path, "x"))


def test_alphapose_nan_and_malformed(tmp_path):
    path = tmp_path / "a.json"
    entry = alphapose_entry()
    entry["keypoints"][0] = float("nan")
    path.write_text(json.dumps([entry]))  # json writes NaN, which Python reads back
    (det,) = read_alphapose(path)
    assert det.keypoints[0, 2] == 0 and np.isfinite(det.keypoints).all()
    path.write_text('[{"image_id": 1,\n "keypoints": [1, 2')
    with pytest.raises(InputError, match="malformed JSON") as err:
        read_alphapose(path)
    assert err.value.entry.startswith("line 2")


def test_coco_results_and_dataset(tmp_path):
    results = [{k: v for k, v in alphapose_entry(frame=0).items() if k not in ("idx", "box")} | {"image_id": 12}]
    (tmp_path / "r.json").write_text(json.dumps(results))
    (det,) = read_coco(tmp_path / "r.json")
    assert det.frame == 12 and det.track_id is None and det.box[3] > det.box[1]  # box from keypoints
    dataset = {"images": [{"id": 5, "file_name": "video_0001/00042.png"}],
               "annotations": [{**results[0], "image_id": 5, "bbox": [1, 2, 3, 4]}]}
    (tmp_path / "d.json").write_text(json.dumps(dataset))
    (det,) = read_coco(tmp_path / "d.json")
    assert det.frame == 42 and det.box.tolist() == [1, 2, 4, 6]


def test_alphapose_source_partial_poses(tmp_path):
    """Poses for part of a track's frames: pose_mask marks them, all frames stay labelled."""
    root = write_tree(tmp_path / "J")
    poses = tmp_path / "poses"
    poses.mkdir()
    entries = [alphapose_entry(frame=f) | {"box": [100 + 2 * f, 200, 40, 100]} for f in range(0, 10, 2)]
    (poses / "video_0001.json").write_text(json.dumps(entries))
    (track,) = JaadSource(str(root), poses=str(poses)).load()["train"][:1]
    assert track.pose_mask.tolist() == [True, False] * 5 and (track.labels >= 0).all()
    (only_posed,) = JaadSource(str(root), poses=str(poses), require_pose=True).load()["train"][:1]
    assert ((only_posed.labels >= 0) == only_posed.pose_mask).all()


def test_link_detections_gap_and_crossing():
    from pedstate.tracks.detections import Detection

    kp = np.zeros((17, 3), np.float32)
    a = [Detection(f, np.array([10 + 3 * f, 0, 40 + 3 * f, 90], np.float32), kp) for f in range(10) if f != 4]
    b = [Detection(f, np.array([400 - 3 * f, 0, 430 - 3 * f, 90], np.float32), kp) for f in range(10)]
    tracks = link_detections(a + b, max_gap=1)
    assert sorted(len(t) for t in tracks) == [9, 10]
    assert all((t.labels == -1).all() and np.all(np.diff(t.frames) > 0) for t in tracks)
    assert len(link_detections(a, max_gap=0)) == 2  # the gap at frame 4 ends the track


def test_detector_boxes_replace_the_annotated_ones_where_a_pose_is_attached(tmp_path):
    """``data.box_source=detector``: a matched frame carries its pose entry's box (what predict
    reads from pose files); a frame without a pose keeps the annotator's; the default key holds."""
    from tests.helpers.tracks import make_track

    def attached(detector_boxes: bool):
        track = make_track(6)
        track.pose_mask[:] = False
        annotated = track.boxes.copy()
        shifted = annotated + np.array([3.0, -2.0, 5.0, 4.0])  # overlaps the annotation (IoU > 0.3)
        dets = [Detection(int(f), shifted[i], track.keypoints[i]) for i, f in enumerate(track.frames) if i != 2]
        attach_poses([track], dets, 0.3, detector_boxes=detector_boxes)
        return track, annotated, shifted

    track, annotated, shifted = attached(False)
    assert np.array_equal(track.boxes, annotated)
    track, annotated, shifted = attached(True)
    assert np.allclose(track.boxes[[0, 1, 3, 4, 5]], shifted[[0, 1, 3, 4, 5]])
    assert np.array_equal(track.boxes[2], annotated[2]) and not track.pose_mask[2]

    root = write_tree(tmp_path / "J", videos=("video_0001",), splits={"s": {"train": ["video_0001"]}})
    key = lambda **kw: JaadSource(str(root), split="s", **kw).cache_key()["settings"]  # noqa: E731
    assert "box_source" not in key() and key(box_source="annotation") == key()
    assert key(box_source="detector")["box_source"] == "detector"
    with pytest.raises(InputError, match="data.box_source must be one of"):
        JaadSource(str(root), box_source="tracker")
