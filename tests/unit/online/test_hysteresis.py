"""Hysteresis states (pedstate.online.hysteresis) against a frame-by-frame reference, and where
they are used: predict's state column and evaluate's "hysteresis" metrics."""

from __future__ import annotations

import numpy as np
import pytest

from pedstate.evaluation.protocol import evaluate_predictions
from pedstate.metrics.track_metrics import TrackPrediction, flicker
from pedstate.online.hysteresis import Hysteresis


def reference(p, enter, leave):
    state, out = None, []
    for q in p:
        if state is None:
            state = q >= (enter + leave) / 2
        elif q >= enter:
            state = True
        elif q < leave:
            state = False
        out.append(state)
    return np.array(out, bool)


def wobbly(seed, T=200):
    """A smooth walking probability with noise that crosses 0.5 often."""
    rng = np.random.default_rng(seed)
    base = 0.5 + 0.4 * np.sin(np.linspace(0, 3 * np.pi, T) + seed)
    return np.clip(base + rng.normal(0, 0.2, T), 0, 1)


CASES = [(0.5, 0.5), (0.7, 0.3), (0.6, 0.45), (1.0, 0.0), (0.9, 0.9)]


@pytest.mark.parametrize("enter,leave", CASES)
@pytest.mark.parametrize("seed", range(3))
def test_track_and_step_equal_the_reference(enter, leave, seed):
    p, h = wobbly(seed), Hysteresis(enter, leave)
    ref = reference(p, enter, leave)
    assert np.array_equal(h.track(p), ref)
    state = None  # one step per frame, three tracks at once
    streams = np.stack([p, p[::-1], wobbly(seed + 10)], 1)
    for t, row in enumerate(streams):
        state = h.step(state, row)
        assert state[0] == ref[t]
        # a track that starts now takes the start rule, the others keep their state
        fresh = h.step(state, row, new=np.array([True, False, False]))
        assert fresh[0] == reference(row[:1], enter, leave)[0] and np.array_equal(fresh[1:], h.step(state, row)[1:])
    assert np.array_equal(h.track(p[:1]), ref[:1]) and len(h.track(np.zeros(0))) == 0


def test_equal_thresholds_are_the_plain_threshold():
    p = wobbly(0)
    assert np.array_equal(Hysteresis(0.5, 0.5).track(p), p >= 0.5)
    with pytest.raises(ValueError, match="leave <= enter"):
        Hysteresis(0.3, 0.7)


def test_a_wider_band_flickers_less_on_noisy_probabilities():
    rng = np.random.default_rng(0)
    preds = [TrackPrediction(f"v/{i}", np.arange(200), wobbly(i), (rng.random(200) < 0.5).astype(np.int8),
                             None, None) for i in range(5)]
    plain = evaluate_predictions(preds)
    banded = evaluate_predictions(preds, hysteresis=Hysteresis(0.75, 0.25))["hysteresis"]
    assert banded["flicker"]["predicted_per_100"] < plain["flicker"]["predicted_per_100"] / 2
    states = [TrackPrediction(pr.key, pr.frames, reference(pr.p_walking, 0.75, 0.25).astype(float), pr.labels,
                              None, None) for pr in preds]
    assert banded["flicker"] == flicker(states)
    y = np.concatenate([pr.labels for pr in preds])
    s = np.concatenate([st.p_walking for st in states]) == 1
    assert banded["metrics"]["accuracy"] == pytest.approx(np.mean(s == (y == 1)))
    assert "auroc" not in banded["metrics"] and banded["enter"] == 0.75


def test_the_estimator_keeps_each_tracks_hysteresis_state_across_births_and_gaps():
    from pedstate.online import OnlineEstimator
    from pedstate.online.numpy_net import NumpyNet
    from pedstate.online.step import fold_weights
    from tests.helpers.checkpoints import CONFIGS, make_net
    from tests.helpers.tracks import make_track

    cfg = CONFIGS["pose_box"]
    net = make_net(cfg)
    tracks = {1: make_track(30, walking=True, seed=1), 2: make_track(30, walking=False, seed=2)}
    present = {1: range(30), 2: [f for f in range(8, 30) if f not in (15, 16)]}  # born late, a gap

    def stream(band):
        est = OnlineEstimator(NumpyNet(fold_weights(net), net.config.rnn), cfg, max_age=3, hysteresis=band)
        seen = {k: ([], []) for k in tracks}
        for f in range(30):
            ids = [k for k in tracks if f in present[k]]
            p = est.update_arrays(f, np.array(ids), np.stack([tracks[k].keypoints[f] for k in ids]),
                                  np.stack([tracks[k].boxes[f] for k in ids]))
            for k, q, w in zip(ids, p, est.walking(ids)):
                seen[k][0].append(q), seen[k][1].append(w)
        return est, seen

    _, plain = stream(Hysteresis())
    p = np.concatenate([q for q, _ in plain.values()])  # an untrained net: p in a narrow range
    band = Hysteresis(float(np.quantile(p, 0.7)), float(np.quantile(p, 0.3)))
    est, seen = stream(band)
    for k, (q, w) in seen.items():
        assert np.array_equal(q, plain[k][0]) and np.array_equal(w, band.track(np.array(q))), k
    assert any(len(set(w)) == 2 for _, w in seen.values()), "the test should see a state change"
    with pytest.raises(KeyError, match="not held"):
        est.walking([5])
    with pytest.raises(ValueError, match="hysteresis=Hysteresis"):
        OnlineEstimator(NumpyNet(fold_weights(net), net.config.rnn), cfg).walking([1])
