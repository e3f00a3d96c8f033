"""Feature extraction: invariances, degenerate poses, flips, against a per-frame reference."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pedstate.features import FeatureConfig, extract, group_dims
from pedstate.features.pose import SEGMENTS
from pedstate.tracks.keypoints import J
from pedstate.tracks.track import Track
from tests.helpers.tracks import make_track

ALL = FeatureConfig(groups=["position", "distance", "angle", "angle_dynamic", "box"])
# The box group reads image position (ego-motion compensation), so it is not translation
# invariant by design; tests/unit/features/test_box_features.py covers it.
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


# A hand-made pose in pixels (image y points down), every coordinate chosen so that the
# features are worked out by hand below: the right arm and leg hang straight down, the left
# arm points straight out, the left shank slopes down at 45 degrees.
HAND_POSE = {
    "nose": (100, 0), "l_eye": (105, 5), "r_eye": (95, 5), "l_ear": (110, 10), "r_ear": (90, 10),
    "l_shoulder": (120, 40), "r_shoulder": (80, 40), "l_elbow": (140, 40), "r_elbow": (80, 80),
    "l_wrist": (160, 40), "r_wrist": (80, 120), "l_hip": (110, 100), "r_hip": (80, 100),
    "l_knee": (110, 150), "r_knee": (80, 150), "l_ankle": (160, 200), "r_ankle": (80, 200),
}  # fmt: skip


def hand_pose_track(frames: int = 2) -> Track:
    kp = np.zeros((frames, 17, 3), np.float32)
    for name, xy in HAND_POSE.items():
        kp[:, J[name]] = (*xy, 0.9)
    boxes = np.tile(np.array([80.0, 0.0, 160.0, 200.0], np.float32), (frames, 1))
    return Track("video_hand", "0_1_hand", np.arange(frames), kp, boxes, np.ones(frames, int), np.ones(frames, bool))


def test_features_of_a_hand_made_pose_follow_the_papers_definitions():
    """Paper II-B, with numbers worked out by hand for HAND_POSE. H, the pose's height: nose
    y=0 to ankles y=200, so 200 px; neck: the shoulders' midpoint (100, 40); hip width 30 px."""
    f = extract(hand_pose_track(), FeatureConfig(groups=["position", "distance", "angle"], dynamic=False))
    # Position: each limb joint minus the neck, divided by H; (x, y) per joint.
    position = [0.2, 0.0,  -0.1, 0.2,  0.3, 0.0,  -0.1, 0.4,  # elbows l, r; wrists l, r
                0.05, 0.3,  -0.1, 0.3,  0.05, 0.55,  -0.1, 0.55,  0.3, 0.8,  -0.1, 0.8]  # hips, knees, ankles
    np.testing.assert_allclose(f["position"][0], position, atol=1e-6)
    # Distance, left minus right of ankles, knees, wrists, elbows: |d| / hip width, dx / H, dy / H.
    # Ankles (80, 0), knees (30, 0), wrists (80, -80), elbows (60, -40).
    distance = [80 / 30, 30 / 30, 80 * math.sqrt(2) / 30, math.sqrt(60**2 + 40**2) / 30,
                0.4, 0.15, 0.4, 0.3,
                0.0, 0.0, -0.4, -0.2]
    np.testing.assert_allclose(f["distance"][0], distance, atol=1e-6)
    # Angle of each segment to the horizontal, counter-clockwise with y up: left upper arm and
    # forearm 0, left thigh -90 deg, left shank -45 deg, the right ones all -90 deg; then left
    # minus right per segment; then wrist/ankle to the opposite elbow/knee: r_wrist->l_elbow
    # (60 right, 80 up), l_wrist->r_elbow (80 left, 40 down), r_ankle->l_knee (30 right, 50 up),
    # l_ankle->r_knee (80 left, 50 up). Encoded as the sines, then the cosines.
    q = math.pi / 2
    angle = [0, 0, -q, -q / 2, -q, -q, -q, -q,
             q, q, 0, q / 2,
             math.atan2(80, 60), math.atan2(-40, -80), math.atan2(50, 30), math.atan2(50, -80)]
    np.testing.assert_allclose(f["angle"][0], np.concatenate([np.sin(angle), np.cos(angle)]), atol=1e-6)
    for group in f.values():  # a pose that does not move: the same features in every frame
        np.testing.assert_array_equal(group[0], group[1])
