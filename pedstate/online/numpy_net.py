"""The network step in NumPy float32 from folded weights (``step.fold_weights``): no torch at run time.

Per step: one block-diagonal matmul for all group embeddings (BatchNorm folded in), tanh, and per
RNN layer one matmul of [input, h] with the fused gate matrix. Buffers are preallocated and
reused, so a step allocates almost nothing; sigmoid is 0.5 tanh(x/2) + 0.5 (no overflow).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


class NumpyNet:
    """Example:
        >>> rng = np.random.default_rng(0)
        >>> w = {"emb_w": rng.normal(size=(5, 16)), "emb_b": np.zeros(16), "rnn_w0": rng.normal(size=(80, 256)),
        ...      "rnn_b0": np.zeros(256), "head_w": rng.normal(size=64), "head_b": np.zeros(())}
        >>> p, s = NumpyNet(w, rnn="gru").step(np.ones((2, 5), np.float32), np.zeros((2, 64), np.float32))
        >>> p.shape, s.shape
        ((2,), (2, 64))
    """

    name = "numpy"

    def __init__(self, weights: dict[str, np.ndarray], rnn: str, capacity: int = 64):
        self.w = {k: np.ascontiguousarray(v, np.float32) for k, v in weights.items()}
        self.lstm = rnn == "lstm"
        self.layers = sum(k.startswith("rnn_w") for k in self.w)
        self.hidden = len(self.w["head_w"])
        self.state_size = self.layers * self.hidden * (2 if self.lstm else 1)
        self.capacity = 0
        self._grow(capacity)

    @classmethod
    def load(cls, path: str | Path) -> NumpyNet:
        """From the ``.npz`` that ``pedstate.export`` writes beside the ONNX model."""
        with np.load(path) as z:
            weights = {k: z[k] for k in z.files if k != "rnn"}
            return cls(weights, str(z["rnn"]))

    def _grow(self, n: int) -> None:
        H, L = self.hidden, self.layers
        self.capacity = n
        # xh[l] holds [layer input, h_l] side by side, so each layer is one matmul.
        self.xh = [np.zeros((n, len(self.w[f"rnn_w{l}"])), np.float32) for l in range(L)]
        self.gates = np.zeros((n, 4 * H), np.float32)
        self.tmp = np.zeros((n, H), np.float32)
        self.out = np.zeros((n, self.state_size), np.float32)
        self.logit = np.zeros(n, np.float32)

    def step(self, x: np.ndarray, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """x (N, D) float32, state (N, S) -> p_walking (N,) (new array), state (N, S) (a reused buffer)."""
        n, H, L, w = len(x), self.hidden, self.layers, self.w
        if n > self.capacity:
            self._grow(max(n, 2 * self.capacity))
        E = len(w["emb_b"])
        inp = self.xh[0][:n, :E]
        np.matmul(x, w["emb_w"], out=inp)
        inp += w["emb_b"]
        np.tanh(inp, out=inp)
        out, g, tmp = self.out[:n], self.gates[:n], self.tmp[:n]
        for l in range(L):
            xh = self.xh[l][:n]
            din = xh.shape[1] - H
            h = xh[:, din:]
            h[:] = state[:, l * H:(l + 1) * H]
            np.matmul(xh, w[f"rnn_w{l}"], out=g)
            g += w[f"rnn_b{l}"]
            h_new = out[:, l * H:(l + 1) * H]
            if self.lstm:
                c = state[:, (L + l) * H:(L + l + 1) * H]
                _sigmoid(g[:, :2 * H])
                _sigmoid(g[:, 3 * H:])
                np.tanh(g[:, 2 * H:3 * H], out=g[:, 2 * H:3 * H])
                c_new = out[:, (L + l) * H:(L + l + 1) * H]
                np.multiply(g[:, H:2 * H], c, out=c_new)  # f * c
                np.multiply(g[:, :H], g[:, 2 * H:3 * H], out=tmp)  # i * g
                c_new += tmp
                np.tanh(c_new, out=h_new)
                h_new *= g[:, 3 * H:]
            else:
                _sigmoid(g[:, :2 * H])
                nn = g[:, 2 * H:3 * H]
                np.multiply(g[:, :H], g[:, 3 * H:], out=tmp)  # r * (W_hn h + b_hn)
                nn += tmp
                np.tanh(nn, out=nn)
                np.subtract(h, nn, out=h_new)  # h' = n + z (h - n)
                h_new *= g[:, H:2 * H]
                h_new += nn
            if l + 1 < L:
                self.xh[l + 1][:n, :H] = h_new
        logit = self.logit[:n]
        np.matmul(out[:, (L - 1) * H:L * H], w["head_w"], out=logit)
        logit += w["head_b"]
        return _sigmoid(logit.copy()), out


def _sigmoid(a: np.ndarray) -> np.ndarray:
    """In place: sigmoid(a) = 0.5 tanh(a / 2) + 0.5."""
    a *= 0.5
    np.tanh(a, out=a)
    a *= 0.5
    a += 0.5
    return a
