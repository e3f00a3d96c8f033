"""The drift group on hand-computed cases: a walker's sideways speed per body length, ~0 for a
static body seen from a car driving forward; the stream equal to the batch."""

from __future__ import annotations

import numpy as np

from pedstate.features.drift import HORIZON, DriftStream, drift_features
from pedstate.tracks.keypoints import J

T, LENGTH = 40, 200.0


def body(neck: np.ndarray) -> np.ndarray:
    """(T, 2) neck positions -> (T, 17, 3) keypoints: shoulders on the neck, ankles LENGTH below it."""
    kp = np.zeros((len(neck), 17, 3), np.float32)
    kp[..., 2] = 1.0
    kp[:, [J["l_shoulder"], J["r_shoulder"]], :2] = neck[:, None]
    kp[:, [J["l_ankle"], J["r_ankle"]], :2] = neck[:, None] + [0.0, LENGTH]
    return kp


def streamed(kp: np.ndarray, width: float = 1920.0) -> np.ndarray:
    s = DriftStream(1, width)
    return np.concatenate([s.step(kp[t:t + 1], kp[t:t + 1, :, 2] > 0.2, np.array([t == 0]), np.array([0]))
                           for t in range(len(kp))])


def test_a_sideways_walker_drifts_at_its_speed_per_body_length():
    t = np.arange(T)
    kp = body(np.column_stack([300 + 2.0 * t, np.full(T, 400.0)]))  # 2 px a frame, still camera
    f = drift_features(kp, kp[..., 2] > 0.2)
    np.testing.assert_allclose(f[-1], [2 * 30 / LENGTH, 0.0] * 3, atol=1e-6)  # 0.3 body lengths a second
    assert (f[0] == 0).all()  # nothing to difference at the first frame
    np.testing.assert_allclose(streamed(kp), f, atol=1e-6)


def test_a_static_body_seen_from_a_car_driving_forward_gives_about_zero():
    width = 1280.0
    centre = np.array([0.5, HORIZON]) * width
    kp = body(np.full((T, 2), [1000.0, 300.0]))
    grow = 1.005 ** np.arange(T)  # every keypoint scaled about the image centre, 15% a second
    kp[..., :2] = centre + grow[:, None, None] * (kp[..., :2] - centre)
    f = drift_features(kp, kp[..., 2] > 0.2, width)
    mid = 0.5 * (kp[:, J["l_shoulder"], :2] + kp[:, J["l_ankle"], :2])
    length = np.hypot(*(kp[:, J["l_ankle"], :2] - kp[:, J["l_shoulder"], :2]).T)
    raw = (mid[-1, 0] - mid[-3, 0]) / 2 / length[-1] * 30  # the image velocity itself, per body length
    assert raw > 0.15
    assert np.abs(f).max() < 0.02  # the flow's second-order remainder over 30 frames
    np.testing.assert_allclose(streamed(kp, width), f, atol=1e-6)
    assert np.abs(drift_features(kp, kp[..., 2] > 0.2)[-1, 0]) > 0.05  # the wrong width: the wrong centre
