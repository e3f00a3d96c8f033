"""The fast backend: ``NumpyNet``'s folded weights run by BLAS and compiled kernels (``kernels``, numba).

Per step: the group embeddings as one BLAS product per diagonal block of the embedding matrix
(BatchNorm folded in; the dense product is 4x the work) and a compiled bias+tanh pass, then per
RNN layer two BLAS matmuls, input and hidden gates (the GRU's fused [x, h] matrix has two zero
blocks, a third more work), and one compiled loop for sigmoid/tanh/blend that writes the new
state straight into the caller's slot rows. Up to ``SMALL`` rows every matmul is a compiled loop:
a BLAS call's overhead is most of the cost there. Buffers are preallocated.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from pedstate.online import kernels

SMALL = 16  # up to this many rows, matmuls run in a compiled loop instead of a BLAS call
INSTALL = "the fast backend needs numba: pip install 'pedstate[deploy]' (or numba), or use backend='numpy'"


class FastNet:
    """``NumpyNet``'s interface and weights (``step.fold_weights``), plus ``step_slots``, which updates
    the estimator's slot rows in place. Needs numba; equal to the torch step to ~1e-6 (tests).
    """

    name = "fast"
    jit = True  # the estimator computes features with the compiled kernel too

    def __init__(self, weights: dict[str, np.ndarray], rnn: str, capacity: int = 64):
        if not kernels.AVAILABLE:
            raise ImportError(INSTALL)
        w = {k: np.ascontiguousarray(v, np.float32) for k, v in weights.items()}
        self.lstm = rnn == "lstm"
        self.layers = sum(k.startswith("rnn_w") for k in w)
        self.hidden = H = len(w["head_w"])
        self.state_size = self.layers * H * (2 if self.lstm else 1)
        self.emb_w, self.emb_b = w["emb_w"], w["emb_b"]
        self.blocks = blocks(self.emb_w)
        self.wi, self.wh, self.b = [], [], []
        for l in range(self.layers):
            W, b = w[f"rnn_w{l}"], w[f"rnn_b{l}"]
            din = len(W) - H
            if self.lstm:  # gates i, f, g, o
                self.wi.append(np.ascontiguousarray(W[:din])), self.wh.append(np.ascontiguousarray(W[din:]))
            else:  # fused columns r, z, n(input), n(hidden) -> input (r, z, n), hidden (r, z, n)
                self.wi.append(np.ascontiguousarray(W[:din, :3 * H]))
                self.wh.append(np.ascontiguousarray(np.concatenate([W[din:, :2 * H], W[din:, 3 * H:]], 1)))
            self.b.append(b)
        self.head_w, self.head_b = w["head_w"][:, None].copy(), np.float32(w["head_b"].item())  # (H, 1)
        self.capacity = 0
        self._grow(capacity)
        t = time.perf_counter()  # numba compiles on the first call: now, not on the first frame
        self.step(np.zeros((1, len(self.emb_w)), np.float32), np.zeros((1, self.state_size), np.float32))
        self.compile_s = time.perf_counter() - t  # later nets of this process reuse the compiled code

    @classmethod
    def load(cls, path: str | Path) -> FastNet:
        """From the ``.npz`` that ``pedstate.export`` writes (the NumPy backend's weights)."""
        with np.load(path) as z:
            return cls({k: z[k] for k in z.files if k != "rnn"}, str(z["rnn"]))

    def _grow(self, n: int) -> None:
        H, G = self.hidden, (4 if self.lstm else 3) * self.hidden
        self.capacity = n
        self.e = np.zeros((n, len(self.emb_b)), np.float32)
        self.e_t = np.zeros((len(self.emb_b), n), np.float32)
        self.h = [np.zeros((n, H), np.float32) for _ in range(self.layers)]
        self.out = [np.zeros((n, H), np.float32) for _ in range(self.layers)]
        self.gi, self.gh = np.zeros((n, G), np.float32), np.zeros((n, G), np.float32)
        self.logit = np.zeros((n, 1), np.float32)

    def step_slots(self, x: np.ndarray, state: np.ndarray, slots: np.ndarray, new: np.ndarray) -> np.ndarray:
        """x (N, D) float32; state (slots, S) float32 C-contiguous, rows ``slots`` read and updated in place
        (rows flagged ``new`` start from zero) -> p_walking (N,)."""
        n, H, L = len(x), self.hidden, self.layers
        if n > self.capacity:
            self._grow(max(n, 2 * self.capacity))
        gi, gh = self.gi[:n], self.gh[:n]
        if n <= SMALL:
            mm, inp = kernels.matmul, self.e[:n]
            mm(np.ascontiguousarray(x), self.emb_w, inp)
            kernels.bias_tanh(inp, self.emb_b)
        else:  # BLAS reads x and writes e in any layout with one unit stride
            mm, e_t = np.matmul, self.e_t[:, :n]
            for (r0, r1), (c0, c1), w_t in self.blocks:  # e^T = W^T x^T, block by block
                np.matmul(w_t, x.T[r0:r1], out=e_t[c0:c1])
            kernels.bias_tanh_rows(e_t, self.emb_b)
            inp = e_t.T
        kernels.start(state, slots, new)
        for l in range(L):
            h, out = self.h[l][:n], self.out[l][:n]
            kernels.gather(state, slots, l * H, h)
            mm(inp, self.wi[l], gi)
            mm(h, self.wh[l], gh)
            if self.lstm:
                kernels.lstm_cell(gi, gh, self.b[l], state, slots, l * H, (L + l) * H, out)
            else:
                kernels.gru_cell(gi, gh, self.b[l], h, state, slots, l * H, out)
            inp = out
        logit, p = self.logit[:n], np.empty(n, np.float32)
        mm(inp, self.head_w, logit)
        kernels.head(logit, self.head_b, p)
        return p

    def step(self, x: np.ndarray, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The shared backend interface: x (N, D), state (N, S) -> p_walking (N,), new state (N, S)."""
        state = np.array(state, np.float32, order="C")
        x = np.asarray(x, np.float32)
        p = self.step_slots(x, state, np.arange(len(x)), np.zeros(len(x), bool))
        return p, state



def blocks(w: np.ndarray, most: int = 8) -> list:
    """The embedding matrix's diagonal blocks ((row0, row1), (col0, col1), block^T): columns whose
    nonzero rows span the same range form a block; rows outside it are zero there, so the blocks'
    products are exactly the dense one. One dense block if there would be more than ``most``."""
    nz = w != 0
    lo = np.where(nz.any(0), nz.argmax(0), 0)
    hi = np.where(nz.any(0), len(w) - nz[::-1].argmax(0), 0)
    cuts = [0, *np.flatnonzero((np.diff(lo) != 0) | (np.diff(hi) != 0)) + 1, w.shape[1]]
    if len(cuts) - 1 > most:
        cuts, lo, hi = [0, w.shape[1]], np.zeros_like(lo), np.full_like(hi, len(w))
    out = []
    for c0, c1 in zip(cuts[:-1], cuts[1:]):
        r0, r1 = int(lo[c0:c1].min()), int(max(hi[c0:c1].max(), lo[c0:c1].min()))
        out.append(((r0, r1), (c0, c1), np.ascontiguousarray(w[r0:r1, c0:c1].T)))
    return out
