"""The network's temperature (calibrated P(walking)) in every path that runs it: the batch forward,
the torch step, the ONNX graph, the folded NumPy and compiled weights, the exported files; and a
checkpoint written before the buffer existed loads as temperature 1.0."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from pedstate.evaluation.calibrate import write_temperature
from pedstate.model.checkpoint import load_checkpoint
from pedstate.online.numpy_net import NumpyNet
from pedstate.online.step import StepModule, TorchBackend, fold_weights, state_size
from pedstate.prediction.batch import predict_features
from tests.helpers.checkpoints import CONFIGS, make_net, save_checkpoint

T = 2.5


def inputs(net, n=32, seed=0):
    rng = np.random.default_rng(seed)
    D, S = sum(net.config.group_dims.values()), state_size(net.hparams())
    return rng.normal(size=(n, D)).astype(np.float32), rng.normal(0, 0.5, (n, S)).astype(np.float32)


@pytest.mark.parametrize("rnn", ["gru", "lstm"])
def test_every_backend_divides_the_logit_by_the_temperature(rnn):
    net = make_net(CONFIGS["all"], rnn)
    x, s = inputs(net)
    p1, s1 = TorchBackend(net).step(x, s)
    net.temperature.fill_(T)
    pT, sT = TorchBackend(net).step(x, s)
    logit1 = np.log(p1 / (1 - p1))
    np.testing.assert_allclose(pT, 1 / (1 + np.exp(-logit1 / T)), atol=1e-5)  # sigmoid(logit / T)
    np.testing.assert_array_equal(s1, sT)  # the state does not depend on it
    assert np.all((pT >= 0.5) == (p1 >= 0.5))  # nor does the decision at 0.5
    backends = {"numpy": NumpyNet(fold_weights(net), rnn)}
    pytest.importorskip("onnxruntime")
    from pedstate.online.onnx_net import OnnxNet
    from pedstate.online.step import to_onnx

    backends["onnx"] = OnnxNet(to_onnx(net))
    from pedstate.online import kernels

    if kernels.AVAILABLE:
        from pedstate.online.fast_net import FastNet

        backends["fast"] = FastNet(fold_weights(net), rnn)
    for name, b in backends.items():
        p, st = b.step(x, s.copy())
        np.testing.assert_allclose(p, pT, atol=1e-5, err_msg=name)
        np.testing.assert_allclose(st, sT, atol=1e-5, err_msg=name)


def test_batch_forward_and_step_agree_with_a_temperature():
    net = make_net(CONFIGS["no_dynamic"])
    net.temperature.fill_(T)
    rng = np.random.default_rng(1)
    feats = {g: rng.normal(size=(12, d)).astype(np.float32) for g, d in net.config.group_dims.items()}
    (batch,) = predict_features(net, [feats])
    step, state = StepModule(net), torch.zeros(1, state_size(net.hparams()))
    online = []
    for t in range(12):
        p, state = step(torch.from_numpy(np.concatenate([feats[g][t] for g in net.config.group_dims]))[None], state)
        online.append(float(p))
    np.testing.assert_allclose(batch, online, atol=1e-5)


def test_the_export_carries_the_temperature(tmp_path):
    pytest.importorskip("onnxruntime")
    from pedstate.online.export import export

    ckpt = save_checkpoint(tmp_path / "model.ckpt", CONFIGS["all"])
    write_temperature(ckpt, T)
    net, _, _ = load_checkpoint(ckpt)
    assert float(net.temperature) == T
    meta = export(ckpt, tmp_path / "out" / "model.onnx")
    assert meta["temperature"] == T and json.loads((tmp_path / "out" / "model.json").read_text())["temperature"] == T
    # the frame graph was streamed against the torch estimator (with T) by the export's own check
    assert meta["check"]["onnx"] <= 1e-5
    x, s = inputs(net)
    ref, _ = TorchBackend(net).step(x, s)
    np.testing.assert_allclose(NumpyNet.load(tmp_path / "out" / "model.npz").step(x, s.copy())[0], ref, atol=1e-5)
    net.temperature.fill_(1.0)
    assert np.abs(TorchBackend(net).step(x, s)[0] - ref).max() > 1e-3  # the files hold T, not 1.0


def test_a_checkpoint_without_the_buffer_loads_uncalibrated(tmp_path):
    ckpt = save_checkpoint(tmp_path / "model.ckpt", CONFIGS["box"])
    old = torch.load(ckpt, weights_only=True)
    del old["state_dict"]["net.temperature"]
    torch.save(old, tmp_path / "old.ckpt")
    net, _, _ = load_checkpoint(tmp_path / "old.ckpt")
    assert float(net.temperature) == 1.0
    new, _, _ = load_checkpoint(ckpt)
    x, s = inputs(net)
    np.testing.assert_array_equal(TorchBackend(net).step(x, s)[0], TorchBackend(new).step(x, s)[0])


def test_a_non_positive_temperature_is_refused_by_name(tmp_path):
    from pedstate.errors import InputError

    ckpt = write_temperature(save_checkpoint(tmp_path / "model.ckpt", CONFIGS["box"]), -1.0)
    with pytest.raises(InputError, match="net.temperature"):
        load_checkpoint(ckpt)
