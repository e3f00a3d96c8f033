"""Property-based: random and adversarial poses never make a NaN, and probabilities stay in [0, 1]."""

from __future__ import annotations

import numpy as np
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pedstate.features import FeatureConfig, extract, group_dims
from pedstate.model import MotionStateNet
from pedstate.tracks.track import Track

ALL = FeatureConfig(groups=["position", "distance", "angle", "angle_dynamic", "box"])
NET = MotionStateNet(group_dims(ALL)).eval()

# Extreme values as float32 scalars: hypothesis refuses an element that the float32 array cannot hold
# exactly (1e30 as a Python float is not a float32), so every sampled value is cast first.
coords = st.one_of(
    st.floats(-3000, 3000, width=32),
    st.sampled_from([np.float32(v) for v in (np.nan, np.inf, -np.inf, 0.0, -1e30, 1e30, 1e-30)]),
)
confidences = st.one_of(
    st.floats(-1, 2, width=32), st.sampled_from([np.float32(v) for v in (np.nan, 0.0, 1.0, 0.2)])
)


@st.composite
def tracks(draw):
    T = draw(st.integers(1, 24))
    xy = draw(arrays(np.float32, (T, 17, 2), elements=coords))
    conf = draw(arrays(np.float32, (T, 17, 1), elements=confidences))
    corner = draw(arrays(np.float32, (T, 2), elements=st.floats(-100, 2000, width=32)))
    size = draw(arrays(np.float32, (T, 2), elements=st.floats(0, 600, width=32)))  # zero-size boxes too
    boxes = np.concatenate([corner, corner + size], axis=1)
    pose_mask = draw(arrays(bool, T))
    return Track("v", "t", np.arange(T), np.concatenate([xy, conf], -1), boxes, np.zeros(T), pose_mask)


@settings(max_examples=150, deadline=None)
@given(tracks())
def test_features_and_probabilities_are_finite(track):
    feats = extract(track, ALL)
    for g, x in feats.items():
        assert np.isfinite(x).all(), g
    mask = torch.ones(1, len(track), dtype=torch.bool)
    probs = NET({g: torch.from_numpy(x)[None] for g, x in feats.items()}, mask)[0].softmax(-1)
    assert torch.isfinite(probs).all() and (probs >= 0).all() and (probs <= 1).all()


@st.composite
def frames(draw):
    """A short stream: per frame, some of four track ids with adversarial poses and boxes."""
    out = []
    for _ in range(draw(st.integers(1, 6))):
        ids = draw(st.lists(st.integers(0, 3), min_size=0, max_size=4, unique=True))
        kp = draw(arrays(np.float32, (len(ids), 17, 2), elements=coords))
        conf = draw(arrays(np.float32, (len(ids), 17, 1), elements=confidences))
        corner = draw(arrays(np.float32, (len(ids), 2), elements=st.floats(-100, 2000, width=32)))
        size = draw(arrays(np.float32, (len(ids), 2), elements=st.floats(0, 600, width=32)))
        out.append((np.array(ids, np.int64), np.concatenate([kp, conf], -1), np.concatenate([corner, corner + size], 1)))
    return out


def estimators():
    from pedstate.online import OnlineEstimator
    from pedstate.online.kernels import AVAILABLE
    from pedstate.online.numpy_net import NumpyNet
    from pedstate.online.step import fold_weights

    backends = [("numpy", NumpyNet)]
    if AVAILABLE:
        from pedstate.online.fast_net import FastNet

        backends.append(("fast", FastNet))
    return {name: (lambda cls=cls: OnlineEstimator(cls(fold_weights(NET), "gru"), ALL)) for name, cls in backends}


ESTIMATORS = estimators()


@settings(max_examples=60, deadline=None)
@given(frames(), st.sampled_from(sorted(ESTIMATORS)))
def test_streaming_estimator_outputs_are_probabilities(stream, backend):
    est = ESTIMATORS[backend]()
    for t, (ids, kp, boxes) in enumerate(stream):
        p = est.update_arrays(t, ids, kp, boxes)
        assert p.shape == (len(ids),)
        assert np.isfinite(p).all() and (p >= 0).all() and (p <= 1).all()
