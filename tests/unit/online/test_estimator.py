"""The streaming estimator against the batch model on the same tracks (births, deaths, gaps, missing joints)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from pedstate.features import FeatureConfig, extract
from pedstate.online import OnlineEstimator, kernels
from pedstate.online import frame_graph
from pedstate.online.fast_net import FastNet
from pedstate.online.graph_net import GraphNet
from pedstate.online.numpy_net import NumpyNet
from pedstate.online.onnx_net import OnnxNet
from pedstate.online.step import TorchBackend, fold_weights, to_onnx
from tests.helpers.checkpoints import CONFIGS, make_net
from tests.helpers.tracks import make_track

FRAMES = 60
needs_numba = pytest.mark.skipif(not kernels.AVAILABLE, reason="the fast backend needs numba")
BACKENDS = ["torch", "numpy", "onnx", "graph", pytest.param("fast", marks=needs_numba)]
# and the relative groups without the values they follow (position, distance), out of the usual order
STREAM_CONFIGS = {**CONFIGS, "relative_alone": FeatureConfig(groups=["relative_distance", "angle_dynamic", "relative"]),
                  "drift_alone": FeatureConfig(groups=["drift", "angle_dynamic"]),  # drift without scale, first
                  "age_among": FeatureConfig(groups=["relative", "age", "angle_dynamic", "box"])}  # age between others


def backend(net, name, cfg=None):
    if name == "graph":  # the frame graph: features, network and state in one ONNX graph
        return GraphNet(frame_graph.to_onnx(net, cfg))
    if name == "torch":
        return TorchBackend(net)
    if name == "numpy":
        return NumpyNet(fold_weights(net), net.config.rnn)
    if name == "fast":
        return FastNet(fold_weights(net), net.config.rnn)
    return OnnxNet(to_onnx(net))


def batch_p(net, track, cfg) -> np.ndarray:
    """The reference: MotionStateNet.forward over the whole track."""
    feats = {g: torch.from_numpy(x)[None] for g, x in extract(track, cfg).items()}
    with torch.no_grad():
        logits, _ = net(feats, torch.ones(1, len(track), dtype=torch.bool))
    return logits.softmax(-1)[0, :, 1].numpy()


def scene() -> dict:
    """Track id -> (full track over all frames, observed frame numbers).

    Births and deaths mid-stream, gaps of a few frames, missing joints, one frame with no pose
    and one with a box but no matched pose (``pose_mask`` False: all-zero confidence when streamed),
    and id 3 that dies (unseen > max_age) and comes back as a new track.
    """
    rng = np.random.default_rng(1)
    spans = {1: np.arange(0, 60), 2: np.r_[5:20, 23:40], 3: np.r_[10:25, 40:58], 4: np.r_[30:60],
             5: np.r_[0:12, 13:14, 16:50]}
    out = {}
    for tid, frames in spans.items():
        tr = make_track(FRAMES, walking=tid % 2 == 1, seed=tid, offset=(100.0 * tid, 200.0 + 10 * tid))
        kp = tr.keypoints
        kp[rng.random((FRAMES, 17)) < 0.15, 2] = 0.0  # missing joints
        kp[FRAMES // 2, :, 2] = 0.0  # a frame with no pose at all
        tr.pose_mask[FRAMES // 2 + 5] = False  # its keypoints stay: batch reads the mask
        out[tid] = (tr, frames)
    return out


def observed(track, frames):
    from pedstate.tracks.track import Track

    return Track(track.video, track.track_id, frames, track.keypoints[frames], track.boxes[frames],
                 track.labels[frames], track.pose_mask[frames])


def frame_keypoints(tracks, ids, f) -> np.ndarray:
    """What a caller passes at frame f: a frame without a pose as all-zero confidence."""
    kp = np.stack([tracks[t][0].keypoints[f] for t in ids]) if ids else np.zeros((0, 17, 3), np.float32)
    kp[..., 2] *= np.array([tracks[t][0].pose_mask[f] for t in ids], bool).reshape(-1, 1)
    return kp


def stream(est, tracks) -> dict:
    got = {tid: {} for tid in tracks}
    for f in range(FRAMES):
        ids = [tid for tid, (_, frames) in tracks.items() if f in frames]
        kp = frame_keypoints(tracks, ids, f)
        bx = np.stack([tracks[t][0].boxes[f] for t in ids]) if ids else np.zeros((0, 4), np.float32)
        for t, p in zip(ids, est.update_arrays(f, np.array(ids, np.int64), kp, bx)):
            got[t][f] = p
    return got


@pytest.mark.parametrize("rnn", ["gru", "lstm"])
@pytest.mark.parametrize("features", list(STREAM_CONFIGS))
@pytest.mark.parametrize("name", BACKENDS)
def test_stream_equals_batch(features, rnn, name):
    cfg = STREAM_CONFIGS[features]
    net = make_net(cfg, rnn, seed=len(features))
    tracks = scene()
    est = OnlineEstimator(backend(net, name, cfg), cfg, list(net.config.group_dims), max_age=10, capacity=2)
    got = stream(est, tracks)
    for tid, (tr, frames) in tracks.items():
        # id 3 is unseen for 15 frames > max_age: its second life is a separate batch track.
        lives = [frames[frames < 25], frames[frames >= 40]] if tid == 3 else [frames]
        for life in lives:
            ref = batch_p(net, observed(tr, life), cfg)
            out = np.array([got[tid][f] for f in life])
            np.testing.assert_allclose(out, ref, atol=1e-5, err_msg=f"track {tid}")
    assert np.ptp(np.concatenate([list(g.values()) for g in got.values()])) > 1e-3  # far above the tolerance: the parity check can fail


@pytest.mark.parametrize("rnn", ["gru", "lstm"])
def test_backends_agree_on_two_layers(rnn):
    cfg = CONFIGS["pose_box"]
    net = make_net(cfg, rnn, num_layers=2, hidden_size=32)
    rng = np.random.default_rng(0)
    x = rng.normal(size=(300, sum(net.config.group_dims.values()))).astype(np.float32)
    s = rng.normal(size=(300, 2 * 32 * (2 if rnn == "lstm" else 1))).astype(np.float32)
    names = ["torch", "numpy", "onnx"] + (["fast"] if kernels.AVAILABLE else [])
    outs = [backend(net, name).step(x, s) for name in names]
    for p, st in outs[1:]:
        np.testing.assert_allclose(p, outs[0][0], atol=1e-5)
        np.testing.assert_allclose(st, outs[0][1], atol=1e-5)


@pytest.mark.parametrize("rnn", ["gru", "lstm"])
@pytest.mark.parametrize("features", ["pose_scale", "pose_relative", "pose_drift", "pose_age"])
def test_frame_graph_equals_the_estimator_on_two_layers(features, rnn):
    cfg = CONFIGS[features]
    net = make_net(cfg, rnn, num_layers=2, hidden_size=32)
    tracks = scene()
    ests = [OnlineEstimator(backend(net, name, cfg), cfg, list(net.config.group_dims), max_age=10)
            for name in ("numpy", "graph")]
    want, got = (stream(e, tracks) for e in ests)
    for tid in tracks:
        np.testing.assert_allclose(list(got[tid].values()), list(want[tid].values()), atol=1e-5)



@pytest.mark.parametrize("features", ["pose_scale", "pose_relative", "pose_drift", "pose_age"])
def test_frame_graph_on_degenerate_poses(features):
    """Two valid joints on one pixel, every joint on one pixel, an all-zero pose (OpenPose's missing
    person), horizontal segments, coordinates and confidences out of range: the graph's atan2 is 0
    at (0, 0) as NumPy's is (0 / 0 made it NaN), and it gives what the NumPy backend gives."""
    cfg = CONFIGS[features]
    net = make_net(cfg, "gru")
    rng = np.random.default_rng(3)
    ests = [OnlineEstimator(backend(net, name, cfg), cfg, list(net.config.group_dims)) for name in ("numpy", "graph")]
    for f in range(6):
        kp = np.concatenate([rng.uniform(0, 400, (6, 17, 2)), rng.uniform(0.5, 1, (6, 17, 1))], -1).astype(np.float32)
        kp[0, 7, :2] = kp[0, 5, :2]  # elbow on the shoulder, both valid
        kp[1, :, :2] = 100.0  # every joint on one pixel
        kp[2] = 0.0  # no pose at all
        kp[3, :, 1] = 50.0  # every segment horizontal
        kp[4, 3, :2] = [2e6, np.nan]  # repaired: the joint goes missing
        kp[5, :, 2] = 1.5 if f % 2 else -0.5  # confidences beyond [0, 1]
        want, got = (e.update_arrays(f, np.arange(6), kp) for e in ests)
        assert np.isfinite(got).all()
        np.testing.assert_allclose(got, want, atol=1e-5)

def test_drift_reads_the_image_width():
    """The drift group's flow centre is (W / 2, HORIZON W): every backend takes the camera's width."""
    cfg = CONFIGS["pose_drift"]
    net = make_net(cfg, "gru")
    tracks = scene()
    names = ["numpy", "graph"] + (["fast"] if kernels.AVAILABLE else [])
    got = {(name, w): stream(OnlineEstimator(backend(net, name, cfg), cfg, list(net.config.group_dims), max_age=10,
                                             image_width=w), tracks) for name in names for w in (1280.0, 1920.0)}
    flat = {k: np.array([p for g in v.values() for p in g.values()]) for k, v in got.items()}
    for name in names[1:]:
        np.testing.assert_allclose(flat[name, 1280.0], flat["numpy", 1280.0], atol=1e-5, err_msg=name)
    assert np.abs(flat["numpy", 1280.0] - flat["numpy", 1920.0]).max() > 1e-3


@needs_numba
@pytest.mark.parametrize("rnn", ["gru", "lstm"])
def test_fast_tiles_equal_the_whole_matrix_path(rnn, monkeypatch):
    """The tiled layer pass (sgemm from compiled code, 64 rows a tile: 300 rows end in a partial tile)
    against the whole-matrix np.matmul path that runs where NumPy's OpenBLAS is not found."""
    from pedstate.online import fast_net

    if fast_net._layer is None:
        pytest.skip("NumPy's OpenBLAS sgemm not found: only the whole-matrix path exists here")
    net = make_net(CONFIGS["pose_box"], rnn, num_layers=2, hidden_size=32)
    rng = np.random.default_rng(1)
    x = rng.normal(size=(300, sum(net.config.group_dims.values()))).astype(np.float32)
    s = rng.normal(size=(300, 2 * 32 * (2 if rnn == "lstm" else 1))).astype(np.float32)
    tiled = backend(net, "fast").step(x, s)
    monkeypatch.setattr(fast_net, "_layer", None)
    whole = backend(net, "fast").step(x, s)
    for a, b in zip(tiled, whole):
        np.testing.assert_allclose(a, b, atol=1e-6)
    assert np.ptp(tiled[0]) > 1e-3  # outputs that differ row to row: a wrong tile offset would show


def test_dict_api_and_expiry():
    cfg = CONFIGS["pose_box"]
    net = make_net(cfg)
    a = OnlineEstimator(backend(net, "numpy"), cfg, max_age=2)
    b = OnlineEstimator(backend(net, "numpy"), cfg, max_age=2)
    tracks = {"ped_a": make_track(10, seed=1), "ped_b": make_track(10, seed=2, offset=(900.0, 300.0))}
    for f in range(6):
        present = list(tracks) if f < 3 else ["ped_a"]
        out = a.update(f, {t: tracks[t].keypoints[f] for t in present}, {t: tracks[t].boxes[f] for t in present})
        arr = b.update_arrays(f, np.array(present), np.stack([tracks[t].keypoints[f] for t in present]),
                              np.stack([tracks[t].boxes[f] for t in present]))
        assert list(out) == present
        np.testing.assert_allclose(list(out.values()), arr, atol=1e-7)
    assert list(a.tracks) == ["ped_a"]  # ped_b last seen at frame 2, dropped at frame 5 (> 2 frames)


@pytest.mark.parametrize("gap", [1, 4])  # max_age 2: a gap of 4 frames drops every track
def test_same_ids_as_last_frame_equal_the_general_lookup(gap):
    """The repeated-ids fast path (last call's ids again) against the general one (the ids reordered)."""
    cfg = CONFIGS["all"]
    net = make_net(cfg)
    name = "fast" if kernels.AVAILABLE else "numpy"
    same, mixed = (OnlineEstimator(backend(net, name), cfg, max_age=2) for _ in range(2))
    tracks = [make_track(12, walking=i % 2 == 0, seed=i) for i in range(5)]
    ids = np.array([11, 4, 7, 30, 2])
    frames = [0, 1, 2, 2 + gap, 3 + gap, 3 + 2 * gap]
    for k, f in enumerate(frames):
        kp = np.stack([t.keypoints[k] for t in tracks])
        order = np.roll(np.arange(5), k)  # a different order each call: never the fast path
        p_same = same.update_arrays(f, ids, kp)
        p_mixed = mixed.update_arrays(f, ids[order], kp[order])
        np.testing.assert_allclose(p_same[order], p_mixed, atol=1e-7, err_msg=f"frame {f}")
        if k == 3:
            fresh = OnlineEstimator(backend(net, name), cfg).update_arrays(f, ids, kp)
            assert np.array_equal(p_same, fresh) == (gap > 2)  # dropped tracks start afresh
        if k == 4:
            same.update_arrays(f + 0.5, ids[:0], kp[:0])  # an empty frame in between


def test_bad_calls_are_named():
    cfg = CONFIGS["pose_box"]
    est = OnlineEstimator(backend(make_net(cfg), "numpy"), cfg)
    kp, bx = make_track(2).keypoints, make_track(2).boxes
    est.update_arrays(3, [1, 2], kp, bx)
    with pytest.raises(ValueError, match="frames must increase"):
        est.update_arrays(3, [1, 2], kp, bx)
    with pytest.raises(ValueError, match="appears twice"):
        est.update_arrays(4, [1, 1], kp, bx)  # a known id twice
    with pytest.raises(ValueError, match="appears twice"):
        est.update_arrays(4, [9, 9], kp, bx)  # a new id twice
    assert list(est.tracks) == [1, 2]  # a refused call changes nothing
    with pytest.raises(ValueError, match="box group needs boxes"):
        est.update_arrays(5, [1, 2], kp)
    with pytest.raises(ValueError, match=r"\(N, 17, 3\)"):
        est.update_arrays(6, [1], kp, bx[:1])
    with pytest.raises(KeyError, match="no box"):
        est.update(7, {1: kp[0], 2: kp[1]}, {1: bx[0]})


@needs_numba
@pytest.mark.parametrize("features", ["all", "no_dynamic", "pose_box", "pose_relative", "relative_alone", "pose_drift",
                                      "pose_age", "age_among"])
def test_jit_features_equal_extract(features):
    """The compiled feature pass against ``features.extract`` (pose.py) on each track's observed frames."""
    from pedstate.online.feature_stream import FeatureStream

    cfg = STREAM_CONFIGS[features]
    tracks = scene()
    tr = tracks[2][0]
    tr.keypoints[7, 11, :2] = tr.keypoints[7, 12, :2]  # hips on top of each other (side view)
    tr.keypoints[8, 13, :2] = tr.keypoints[8, 11, :2]  # a thigh of length 0: atan2(0, 0)
    fs = FeatureStream(cfg, capacity=2, jit=True)
    slot = {tid: i for i, tid in enumerate(tracks)}
    fs.resize(len(tracks))
    got = {tid: [] for tid in tracks}
    for f in range(FRAMES):
        ids = [tid for tid, (_, frames) in tracks.items() if f in frames]
        if not ids:
            continue
        kp = frame_keypoints(tracks, ids, f)
        bx = np.stack([tracks[t][0].boxes[f] for t in ids])
        first = np.array([f == tracks[t][1][0] for t in ids])
        rows = fs.step(kp, bx, first, np.array([slot[t] for t in ids]))
        for t, row in zip(ids, rows):
            got[t].append(row.copy())
    for tid, (tr, frames) in tracks.items():
        ref = np.concatenate(list(extract(observed(tr, frames), cfg).values()), axis=1)
        np.testing.assert_allclose(np.array(got[tid]), ref, rtol=1e-6, atol=1e-6, err_msg=f"track {tid}")


def test_kernel_math_matches_numpy():
    """The written-out transcendentals (plain Python where numba is absent) against NumPy."""
    from pedstate.features.pose import wrap

    rng = np.random.default_rng(0)
    y, x = rng.normal(size=500) * 10.0 ** rng.integers(-3, 4, 500), rng.normal(size=500)
    zeros = [(a, b) for a in (0.0, -0.0, 1.0) for b in (0.0, -0.0, -1.0)]
    for yy, xx in [*zip(y, x), *zeros]:
        got, want = kernels.atan2(yy, xx), np.arctan2(yy, xx)
        assert abs(got - want) <= 1e-15 and np.signbit(got) == np.signbit(want), (yy, xx)
    a = np.linspace(-10, 10, 801).astype(np.float32)
    assert max(abs(float(kernels.tanh32(v)) - np.tanh(float(v))) for v in a) < 4e-7
    d = rng.uniform(-2.99 * np.pi, 2.99 * np.pi, 500)
    np.testing.assert_allclose([kernels.wrap(v) for v in d], wrap(d), atol=1e-15)


def test_without_numba_everything_imports_and_numpy_is_the_default():
    code = """
import sys
sys.modules["numba"] = None  # import numba now fails
import pedstate.online.pose_kernel, pedstate.online.fast_net as fast
from pedstate.online import kernels
from pedstate.online.estimator import default_backend
assert not kernels.AVAILABLE and default_backend() == "numpy"
try:
    fast.FastNet({}, "gru")
except ImportError as err:
    assert "numba" in str(err)
else:
    raise AssertionError("FastNet started without numba")
"""
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[3]
    subprocess.run([sys.executable, "-c", code], cwd=root, check=True, timeout=120)


def test_frame_graph_stays_few_nodes():
    """ONNX Runtime's cost at a few pedestrians is mostly per node (~0.6 us each on one core): the
    graph of the four pose groups runs 60 nodes after optimisation (101 before the wide-tensor
    rewrite), with scale 102 (190), the shipped model's (scale and age) 109. A change that adds many
    fails here."""
    from pedstate.features import FeatureConfig
    from pedstate.locations import pretrained_export
    from pedstate.online.onnx_net import optimised_nodes

    cfg = FeatureConfig()
    assert optimised_nodes(frame_graph.to_onnx(make_net(cfg), cfg)) <= 64
    with_scale = FeatureConfig(groups=["position", "distance", "angle", "angle_dynamic", "scale"])
    assert optimised_nodes(frame_graph.to_onnx(make_net(with_scale), with_scale)) <= 106
    assert optimised_nodes(pretrained_export()) <= 113
