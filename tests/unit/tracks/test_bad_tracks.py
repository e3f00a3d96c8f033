"""The rest of the bad-input list: frame order, duplicates, confidences, degenerate tracks."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from pedstate.errors import InputError
from pedstate.features import FeatureConfig, group_dims
from pedstate.model import MotionStateNet
from pedstate.sequences import TrackDataset, TrackFeatures, collate
from pedstate.tracks.alphapose import read_alphapose
from pedstate.tracks.jaad import read_video
from tests.helpers.files import alphapose_entry, box, write_tree
from tests.helpers.tracks import make_track


def test_jaad_out_of_order_frames_are_sorted(tmp_path):
    root = write_tree(tmp_path / "J", boxes="".join(box(f) for f in (3, 0, 2, 1)))
    (track,) = read_video(root / "annotations" / "video_0001.xml")[0]
    assert track.frames.tolist() == [0, 1, 2, 3]


def test_jaad_duplicate_frame_names_the_track(tmp_path):
    root = write_tree(tmp_path / "J", boxes=box(0) + box(1) + box(1))
    path = root / "annotations" / "video_0001.xml"
    with pytest.raises(InputError, match="duplicate frame") as err:
        read_video(path)
    assert err.value.path == str(path) and "0_1_0b" in err.value.entry


def test_jaad_empty_track_is_skipped(tmp_path):
    root = write_tree(tmp_path / "J", boxes=box(0))
    path = root / "annotations" / "video_0001.xml"
    path.write_text(path.read_text().replace("</annotations>", '<track label="pedestrian"></track></annotations>'))
    tracks, _ = read_video(path)
    assert len(tracks) == 1


@pytest.mark.parametrize("conf", [-0.5, float("nan")])
def test_alphapose_negative_or_nan_confidence_names_the_entry(tmp_path, conf):
    entry = alphapose_entry()
    entry["keypoints"][2] = conf
    path = tmp_path / "video_0001.json"
    path.write_text(json.dumps([alphapose_entry(), entry]))
    with pytest.raises(InputError, match="confidence") as err:
        read_alphapose(path)
    assert err.value.entry == "detection 1" and err.value.path == str(path)


def test_alphapose_detection_score_above_one_is_valid(tmp_path):
    path = tmp_path / "video_0001.json"
    path.write_text(json.dumps([alphapose_entry(score=3.1)]))
    (det,) = read_alphapose(path)
    assert det.score == pytest.approx(3.1) and (det.keypoints[:, 2] <= 1).all()


@pytest.mark.parametrize("coord", [1e30, -1e30, np.inf])
def test_huge_coordinates_become_finite_features(coord):
    track = make_track(T=5)
    track.keypoints[2, 9, 0] = coord
    track = type(track)(track.video, track.track_id, track.frames, track.keypoints, track.boxes, track.labels,
                        track.pose_mask)
    feats = TrackFeatures.of(track, FeatureConfig(), flip=False).features
    assert all(np.isfinite(x).all() for x in feats.values())


def test_one_frame_track_is_scored():
    cfg = FeatureConfig()
    net = MotionStateNet(group_dims(cfg)).eval()
    batch = collate([TrackDataset([TrackFeatures.of(make_track(T=n), cfg, flip=False)])[0] for n in (1, 7)])
    probs = net(batch["features"], batch["mask"])[0].softmax(-1)
    assert torch.isfinite(probs).all() and batch["mask"].sum() == 8
