"""Reshaped training copies: each change is what its name says, and nothing else moves."""

from __future__ import annotations

import numpy as np
import pytest

from pedstate.sequences.body_shape import BodyShape
from pedstate.tracks.keypoints import J
from tests.helpers.tracks import make_track

NONE = dict(hip_width=(1, 1), shoulder_width=(1, 1), limb_length=0, torso_length=0)


def spacing(kp, a, b):
    return np.linalg.norm(kp[:, J[a], :2] - kp[:, J[b], :2], axis=1)


def test_size_zero_changes_nothing():
    t = make_track(T=50, seed=1)
    out = BodyShape(**NONE)(t, np.random.default_rng(0))
    np.testing.assert_array_equal(out.keypoints, t.keypoints)
    assert out.labels.tolist() == t.labels.tolist() and out.frames.tolist() == t.frames.tolist()


@pytest.mark.parametrize("pair,key", [(("l_hip", "r_hip"), "hip_width"), (("l_shoulder", "r_shoulder"), "shoulder_width")])
@pytest.mark.parametrize("factor", [0.6, 1.5])
def test_widths_scale_about_the_midpoint_and_move_nothing_else(pair, key, factor):
    t = make_track(T=40, seed=2)
    out = BodyShape(**{**NONE, key: (factor, factor)})(t, np.random.default_rng(0))
    a, b = pair
    np.testing.assert_allclose(spacing(out.keypoints, a, b), factor * spacing(t.keypoints, a, b), rtol=1e-5)
    mid = lambda kp: kp[:, [J[a], J[b]], :2].mean(1)  # noqa: E731
    np.testing.assert_allclose(mid(out.keypoints), mid(t.keypoints), atol=1e-3)
    others = [j for j in range(17) if j not in (J[a], J[b])]
    np.testing.assert_array_equal(out.keypoints[:, others], t.keypoints[:, others])


def test_limbs_scale_segment_by_segment_and_the_torso_carries_the_upper_body():
    t = make_track(T=40, seed=3)
    rng = np.random.default_rng(5)
    out = BodyShape(**{**NONE, "limb_length": 0.2, "torso_length": 0.2})(t, rng)
    thigh = spacing(out.keypoints, "l_hip", "l_knee") / spacing(t.keypoints, "l_hip", "l_knee")
    shank = spacing(out.keypoints, "l_knee", "l_ankle") / spacing(t.keypoints, "l_knee", "l_ankle")
    assert np.ptp(thigh) < 1e-4 and np.ptp(shank) < 1e-4 and abs(thigh[0] - 1) > 1e-3  # one factor per track
    right = spacing(out.keypoints, "r_hip", "r_knee") / spacing(t.keypoints, "r_hip", "r_knee")
    np.testing.assert_allclose(right, thigh, rtol=1e-4)  # left and right alike
    np.testing.assert_array_equal(out.keypoints[:, [J["l_hip"], J["r_hip"]]], t.keypoints[:, [J["l_hip"], J["r_hip"]]])
    torso = lambda kp: kp[:, [J["l_shoulder"], J["r_shoulder"]], :2].mean(1) - kp[:, [J["l_hip"], J["r_hip"]], :2].mean(1)  # noqa: E731
    ratio = np.linalg.norm(torso(out.keypoints), axis=1) / np.linalg.norm(torso(t.keypoints), axis=1)
    assert np.ptp(ratio) < 1e-4 and abs(ratio[0] - 1) > 1e-3


def test_missing_joints_stay_where_they_are():
    t = make_track(T=30, seed=4)
    t.keypoints[:10, J["r_hip"], 2] = 0.0
    out = BodyShape(**{**NONE, "hip_width": (0.5, 0.5)})(t, np.random.default_rng(0))
    np.testing.assert_array_equal(out.keypoints[:10, [J["l_hip"], J["r_hip"]]], t.keypoints[:10, [J["l_hip"], J["r_hip"]]])
    assert np.isfinite(out.keypoints).all()


@pytest.mark.parametrize("bad", [dict(copies=0), dict(hip_width=(1.2, 0.8)), dict(shoulder_width=(0, 1)),
                                 dict(limb_length=-0.1)])
def test_bad_settings_name_the_key(bad):
    with pytest.raises(ValueError, match="loader.body_shape." + next(iter(bad))):
        BodyShape(**bad)
