"""Feature extraction: invariances, degenerate poses, flips, against a per-frame reference."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pedstate.features import FeatureConfig, extract, group_dims
from pedstate.features.pose import SEGMENTS
from pedstate.tracks.keypoints import J
from pedstate.tracks.track import Track
from tests.conftest import make_track

ALL = FeatureConfig(groups=["position", "distance", "angle", "angle_dynamic", "box"])
# The box group reads image position (ego-motion compensation), so it is not translation
# invariant by design; tests/test_box.py covers it.
POSE = FeatureConfig(groups=["position", "distance", "angle", "angle_dynamic"])


def moved(track: Track, scale: float, shift) -> Track:
    kp = track.keypoints.copy()
    kp[..., :2] = kp[..., :2] * scale + np.asarray(shift, np.float32)
    return Track(track.video, track.track_id, track.frames, kp, track.boxes * scale + np.tile(shift, 2),
                 track.labels, track.pose_mask)


@pytest.mark.parametrize("scale,shift", [(1.0, (300.0, -40.0)), (3.5, (0.0, 0.0)), (0.2, (1000.0, 500.0))])
def test_translation_and_scale_invariance(walking_track, scale, shift):
    a, b = extract(walking_track, POSE), extract(moved(walking_track, scale, shift), POSE)
    for g in a:
        np.testing.assert_allclose(a[g], b[g], atol=2e-4, err_msg=g)


def test_dims_match_config():
    for cfg in [ALL, FeatureConfig(groups=["position", "distance", "angle"], dynamic=False)]:
        feats = extract(make_track(T=7), cfg)
        assert {g: x.shape[1] for g, x in feats.items()} == group_dims(cfg)
        assert all(x.dtype == np.float32 and x.shape[0] == 7 for x in feats.values())


def degenerate_tracks():
    t = make_track(T=20)
    side = t.keypoints.copy()
    side[:, [J["l_hip"], J["l_shoulder"]], 0] = side[:, [J["r_hip"], J["r_shoulder"]], 0]  # hip width 0
    missing = t.keypoints.copy()
    missing[:, 5:, 2] = 0.0  # only the face
    collapsed = t.keypoints.copy()
    collapsed[..., :2] = 100.0  # every joint on one pixel
    rows = {"side_view": side, "only_face": missing, "collapsed": collapsed,
            "nothing": np.zeros_like(t.keypoints)}
    out = [pytest.param(Track("v", "x", t.frames, kp, t.boxes, t.labels, t.pose_mask), id=k) for k, kp in rows.items()]
    out.append(pytest.param(make_track(T=1), id="single_frame"))
    no_pose = make_track(T=5)
    no_pose.pose_mask[:] = False
    out.append(pytest.param(no_pose, id="no_pose"))
    return out


@pytest.mark.parametrize("track", degenerate_tracks())
def test_finite_on_degenerate_poses(track):
    for g, x in extract(track, ALL).items():
        assert np.isfinite(x).all(), g


def test_side_view_distance_stays_on_scale():
    t = make_track(T=10)
    kp = t.keypoints.copy()
    kp[:, J["l_hip"], 0] = kp[:, J["r_hip"], 0]
    d = extract(Track("v", "x", t.frames, kp, t.boxes, t.labels, t.pose_mask), FeatureConfig(groups=["distance"]))
    assert np.abs(d["distance"]).max() < 50  # floored hip width keeps |d| / hip width bounded


def test_flip_mirrors_features(walking_track):
    cfg = FeatureConfig(groups=["position", "distance", "angle"], dynamic=False)
    a, b = extract(walking_track, cfg), extract(walking_track.flipped(), cfg)
    # Position x of a mirrored pose: negated, with left/right joints swapped.
    pa, pb = a["position"].reshape(-1, 10, 2), b["position"].reshape(-1, 10, 2)
    swap = [1, 0, 3, 2, 5, 4, 7, 6, 9, 8]
    np.testing.assert_allclose(pb[:, :, 0], -pa[:, swap, 0], atol=1e-4)
    np.testing.assert_allclose(pb[:, :, 1], pa[:, swap, 1], atol=1e-4)
    # Left-right separations: norms equal, dx negated and swapped sign twice (l-r of mirror = -(r-l)) -> equal.
    np.testing.assert_allclose(b["distance"][:, :4], a["distance"][:, :4], atol=1e-4)


def reference_segment_angles(kp: np.ndarray) -> np.ndarray:
    """Per-frame, per-segment Python loop: the straightforward definition."""
    out = np.zeros((len(kp), len(SEGMENTS)))
    for t in range(len(kp)):
        for s, (a, b) in enumerate(SEGMENTS):
            dx, dy = kp[t, b, 0] - kp[t, a, 0], kp[t, b, 1] - kp[t, a, 1]
            out[t, s] = math.atan2(-dy, dx)
    return out


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_angles_match_reference(seed):
    t = make_track(T=15, seed=seed)
    sincos = extract(t, FeatureConfig(groups=["angle"]))["angle"]
    ref = reference_segment_angles(t.keypoints)
    np.testing.assert_allclose(sincos[:, :8], np.sin(ref), atol=1e-5)
    np.testing.assert_allclose(sincos[:, 16:24], np.cos(ref), atol=1e-5)


def test_dynamic_angle_wraps_at_pi():
    t = make_track(T=2)
    kp = t.keypoints.copy()
    a, b = SEGMENTS[0]
    # Segment pointing just above and just below the negative x axis: a jump of ~2pi raw, ~0.02 wrapped.
    kp[0, b, :2] = kp[0, a, :2] + np.array([-10.0, -0.1])
    kp[1, b, :2] = kp[1, a, :2] + np.array([-10.0, 0.1])
    d = extract(Track("v", "x", t.frames, kp, t.boxes, t.labels, t.pose_mask),
                FeatureConfig(groups=["angle_dynamic"]))["angle_dynamic"]
    assert abs(d[1, 0]) < 0.05


def test_missing_joint_zeroes_its_features():
    t = make_track(T=3)
    t.keypoints[:, J["l_ankle"], 2] = 0.0
    d = extract(t, FeatureConfig(groups=["distance"], dynamic=False))["distance"]
    assert (d[:, [0, 4, 8]] == 0).all()  # ankle pair: norm, dx, dy
    assert (d[:, 1] != 0).all()


@pytest.mark.parametrize("groups", [["nope"], [], ["position", "position"]])
def test_bad_group_config_is_rejected(groups):
    with pytest.raises(ValueError, match="features.groups"):
        FeatureConfig(groups=groups)
