"""The network as one step for N pedestrians: the torch backend, the ONNX graph, the folded weights.

Interface shared by every backend: ``step(x (N, D), state (N, S)) -> (p_walking (N,), state (N, S))``
with x the groups concatenated in the network's group order, and the recurrent state flat per
pedestrian: layer-major h for a GRU (S = L*H), then c after h for an LSTM (S = 2*L*H).
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from pedstate.model import MotionStateNet


def state_size(net_cfg: dict) -> int:
    return net_cfg["num_layers"] * net_cfg["hidden_size"] * (2 if net_cfg["rnn"] == "lstm" else 1)


class StepModule(nn.Module):
    """One eval-mode step of a MotionStateNet on flat inputs; exported to ONNX as it is.

    Example:
        >>> net = MotionStateNet({"position": 20, "box": 5}).eval()
        >>> p, s = StepModule(net)(torch.randn(3, 25), torch.zeros(3, 64))
        >>> p.shape, s.shape
        (torch.Size([3]), torch.Size([3, 64]))
    """

    def __init__(self, net: MotionStateNet):
        super().__init__()
        self.net = net.eval()
        self.dims = list(net.config.group_dims.values())
        self.layers, self.hidden = net.config.num_layers, net.config.hidden_size
        self.lstm = net.config.rnn == "lstm"
        self.eval()  # so that exporting (which restores the mode it found) leaves the net in eval

    def forward(self, x: torch.Tensor, state: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        # Eval mode, every row real: GroupEmbedding's masked gather reduces to this.
        parts = torch.split(x, self.dims, dim=1)
        e = torch.cat([torch.tanh(m.norm(m.linear(p))) for m, p in zip(self.net.embed.values(), parts)], dim=1)
        n = x.shape[0]
        h = state.reshape(n, -1, self.layers, self.hidden).permute(1, 2, 0, 3)  # (h|c, L, N, H)
        h0 = (h[0].contiguous(), h[1].contiguous()) if self.lstm else h[0].contiguous()
        out, new = self.net.rnn(e[:, None], h0)
        logits = self.net.logits(out[:, 0])  # calibrated: divided by the net's temperature
        new = torch.stack(new) if self.lstm else new[None]
        return torch.softmax(logits, dim=-1)[:, 1], new.permute(2, 0, 1, 3).reshape(n, -1)


class TorchBackend:
    """Eager torch; inputs and outputs stay NumPy so the estimator is backend-agnostic."""

    name = "torch"

    def __init__(self, net: MotionStateNet):
        self.module = StepModule(net)
        self.state_size = state_size(net.hparams())

    @torch.inference_mode()
    def step(self, x: np.ndarray, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        p, new = self.module(torch.from_numpy(x), torch.from_numpy(state))
        return p.numpy(), new.numpy()


def fold_weights(net: MotionStateNet) -> dict[str, np.ndarray]:
    """Float32 weights for ``NumpyNet``: BatchNorm folded into each group's Linear, the groups as
    one block-diagonal matrix, each RNN layer's gate matmuls fused into one, the head reduced to
    the walking-minus-standing logit (softmax over two classes is the sigmoid of it), divided by
    the net's temperature (so every backend built from these weights is calibrated alike)."""
    cfg, sd = net.config, {k: v.detach().double().numpy() for k, v in net.state_dict().items()}
    E, H = cfg.embed_dim, cfg.hidden_size
    D = sum(cfg.group_dims.values())
    W, b, row = np.zeros((D, E * len(cfg.group_dims))), np.zeros(E * len(cfg.group_dims)), 0
    for i, (g, d) in enumerate(cfg.group_dims.items()):
        p = f"embed.{g}."
        scale = sd[p + "norm.weight"] / np.sqrt(sd[p + "norm.running_var"] + net.embed[g].norm.eps)
        W[row:row + d, i * E:(i + 1) * E] = sd[p + "linear.weight"].T * scale
        b[i * E:(i + 1) * E] = (sd[p + "linear.bias"] - sd[p + "norm.running_mean"]) * scale + sd[p + "norm.bias"]
        row += d
    out = {"emb_w": W, "emb_b": b}
    for l in range(cfg.num_layers):
        wi, wh = sd[f"rnn.weight_ih_l{l}"].T, sd[f"rnn.weight_hh_l{l}"].T  # (in, G*H), (H, G*H)
        bi, bh = sd[f"rnn.bias_ih_l{l}"], sd[f"rnn.bias_hh_l{l}"]
        if cfg.rnn == "gru":  # columns r, z, n(input part), n(hidden part): r gates only the latter
            w = np.zeros((len(wi) + H, 4 * H))
            w[:len(wi), :3 * H], w[len(wi):, :2 * H], w[len(wi):, 3 * H:] = wi, wh[:, :2 * H], wh[:, 2 * H:]
            bias = np.concatenate([bi[:2 * H] + bh[:2 * H], bi[2 * H:], bh[2 * H:]])
        else:  # LSTM columns i, f, g, o
            w, bias = np.concatenate([wi, wh]), bi + bh
        out[f"rnn_w{l}"], out[f"rnn_b{l}"] = w, bias
    t = float(sd.get("temperature", 1.0))
    out["head_w"] = (sd["head.weight"][1] - sd["head.weight"][0]) / t
    out["head_b"] = np.array(sd["head.bias"][1] - sd["head.bias"][0]) / t
    return {k: np.ascontiguousarray(v, np.float32) for k, v in out.items()}


def to_onnx(net: MotionStateNet, opset: int = 17) -> bytes:
    """The network's step alone as ONNX (features computed outside; the benchmark's ``onnx-net``; the export
    writes the frame graph, ``frame_graph.to_onnx``): inputs features (N, D), state (N, S); outputs
    p_walking (N,), state_out."""
    import io
    import warnings

    step = StepModule(net)
    dummy = (torch.zeros(2, sum(step.dims)), torch.zeros(2, state_size(net.hparams())))
    buf = io.BytesIO()
    axes = {"features": {0: "n"}, "state": {0: "n"}, "p_walking": {0: "n"}, "state_out": {0: "n"}}
    # The TorchScript exporter: the dynamo one needs onnxscript, which deploy does not install.
    with warnings.catch_warnings():  # the tracer's notes on nn.GRU's shape checks, constant here
        warnings.simplefilter("ignore")
        torch.onnx.export(step, dummy, buf, dynamo=False, opset_version=opset, input_names=["features", "state"],
                          output_names=["p_walking", "state_out"], dynamic_axes=axes)
    return buf.getvalue()
