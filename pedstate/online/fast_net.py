"""The fast backend: ``NumpyNet``'s folded weights run by BLAS and compiled kernels (``kernels``, numba).

Per step: the group embeddings as one BLAS product per diagonal block of the embedding matrix
(BatchNorm folded in; the dense product is 4x the work) and a compiled bias+tanh pass, then per
RNN layer one compiled pass over the rows, ``TILE`` at a time: the tile's input and hidden gate
products (two sgemm calls into NumPy's own OpenBLAS, made from the compiled loop, so no Python
runs between tiles; the GRU's fused [x, h] matrix has two zero blocks, a third more work), then
the sigmoid/tanh/blend loop on the tile's gates while they are in cache, writing the new state
straight into the caller's slot rows: ~20% faster than whole-matrix products then the gate loop
(measured, 4096 rows, one thread). Where that sgemm symbol is not found the same steps run as
whole-matrix ``np.matmul`` calls. Up to ``SMALL`` rows every matmul is a compiled loop: a BLAS
call's overhead is most of the cost there. Buffers are preallocated.
"""

from __future__ import annotations

import ctypes
import glob
import os
import time
from pathlib import Path

import numpy as np

from pedstate.online import kernels

SMALL = 16  # up to this many rows, matmuls run in a compiled loop instead of a BLAS call
TILE = 64  # rows per tile of the layer pass: 64 measured best of 16..512 (gates 2 x 48 KiB)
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
        # Per layer (w_i (K, G), w_h (H, G), b): the input and hidden gate matrices and the bias. Plain
        # tuples, as the tile buffers below and _SGEMM: numba types those in C at each call, a
        # NamedTuple in Python (~1 us each, where a 17-row GRU layer takes ~12 us).
        self.rnn = []
        for l in range(self.layers):
            W, b = w[f"rnn_w{l}"], w[f"rnn_b{l}"]
            din = len(W) - H
            if self.lstm:  # gates i, f, g, o
                self.rnn.append((np.ascontiguousarray(W[:din]), np.ascontiguousarray(W[din:]), b))
            else:  # fused columns r, z, n(input), n(hidden) -> input (r, z, n), hidden (r, z, n)
                w_h = np.concatenate([W[din:, :2 * H], W[din:, 3 * H:]], 1)
                self.rnn.append((np.ascontiguousarray(W[:din, :3 * H]), np.ascontiguousarray(w_h), b))
        self.head_w, self.head_b = w["head_w"][:, None].copy(), np.float32(w["head_b"].item())  # (H, 1)
        G = (4 if self.lstm else 3) * H
        self.tile = tuple(np.zeros((TILE, width), np.float32) for width in (G, G, H))  # gi, gh, h of one tile
        self.capacity = 0
        self._grow(capacity)
        t = time.perf_counter()  # numba compiles on first call: now (both paths), not on the first frames
        for n in (1, SMALL + 1):
            self.step(np.zeros((n, len(self.emb_w)), np.float32), np.zeros((n, self.state_size), np.float32))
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
        if n <= SMALL:
            mm, inp = kernels.matmul, self.e[:n]
            mm(np.ascontiguousarray(x), self.emb_w, inp)
            kernels.bias_tanh(inp, self.emb_b)
        else:  # BLAS reads x in either order; e row-major: the layer's sgemm is ~10% faster untransposed
            mm, inp = np.matmul, self.e[:n]
            for (r0, r1), (c0, c1), w in self.blocks:  # block by block: the rest of W is zero
                np.matmul(x[:, r0:r1], w, out=inp[:, c0:c1])
            kernels.bias_tanh(inp, self.emb_b)
        kernels.start(state, slots, new)
        for l in range(L):
            out, cols = self.out[l][:n], (l * H, (L + l) * H)  # h, and an LSTM's c, in the state rows
            if n > SMALL and _layer is not None:
                _layer(inp, self.rnn[l], state, slots, cols, self.lstm, out, self.tile, _SGEMM)
            else:
                (w_i, w_h, b), h, gi, gh = self.rnn[l], self.h[l][:n], self.gi[:n], self.gh[:n]
                kernels.gather(state, slots, cols[0], h)
                mm(inp, w_i, gi)
                mm(h, w_h, gh)
                if self.lstm:
                    kernels.lstm_cell(gi, gh, b, state, slots, *cols, out)
                else:
                    kernels.gru_cell(gi, gh, b, h, state, slots, cols[0], out)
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
    """The embedding matrix's diagonal blocks ((row0, row1), (col0, col1), block): columns whose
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
        out.append(((r0, r1), (c0, c1), np.ascontiguousarray(w[r0:r1, c0:c1])))
    return out


def _find_sgemm() -> tuple[int, bool] | None:
    """``cblas_sgemm`` of the OpenBLAS that NumPy loaded (its thread setting included): its address
    and whether its integers are 64-bit; None for another BLAS or none found (the whole-matrix path)."""
    for lib in glob.glob(os.path.join(os.path.dirname(np.__file__), "..", "numpy.libs", "*openblas*")):
        so = ctypes.CDLL(lib)
        for name, ilp64 in (("scipy_cblas_sgemm64_", True), ("cblas_sgemm64_", True), ("cblas_sgemm", False)):
            if hasattr(so, name):
                return ctypes.cast(getattr(so, name), ctypes.c_void_p).value, ilp64
    return None


ROW_MAJOR, NO_TRANS = 101, 111  # the CBLAS enums


def _sgemm_at(int_bits: int):
    """A numba intrinsic ``sgemm(address, m, n, k, a, b, c)``: C (m, n) = A (m, k) @ B (k, n), all
    row-major float32 given by their data pointers, through the cblas_sgemm at ``address``.
    The address is an argument, not a constant in the machine code, so the caller caches on disk."""
    from llvmlite import ir
    from numba import types
    from numba.extending import intrinsic

    @intrinsic
    def sgemm(typingctx, address, m, n, k, a, b, c):
        def codegen(context, builder, signature, args):
            i32, idx, f32, ptr = ir.IntType(32), ir.IntType(int_bits), ir.FloatType(), ir.IntType(8).as_pointer()
            fnty = ir.FunctionType(ir.VoidType(), [i32, i32, i32, idx, idx, idx, f32, ptr, idx, ptr, idx, f32, ptr, idx])
            fn = builder.inttoptr(args[0], fnty.as_pointer())
            M, N, K = (builder.trunc(context.cast(builder, v, t, types.int64), idx) if int_bits < 64
                       else context.cast(builder, v, t, types.int64) for v, t in zip(args[1:4], signature.args[1:4]))
            A, B, C = (builder.inttoptr(v, ptr) for v in args[4:7])
            enum = lambda v: ir.Constant(i32, v)  # noqa: E731
            builder.call(fn, [enum(ROW_MAJOR), enum(NO_TRANS), enum(NO_TRANS), M, N, K, ir.Constant(f32, 1.0),
                              A, K, B, N, ir.Constant(f32, 0.0), C, N])
            return context.get_dummy_value()

        return types.void(address, m, n, k, a, b, c), codegen

    return sgemm


_SGEMM = _find_sgemm() if kernels.AVAILABLE else None
if kernels.AVAILABLE:
    _sgemm32, _sgemm64 = _sgemm_at(32), _sgemm_at(64)


def _layer_py(a, layer, state, slots, cols, lstm, out, tile, sgemm):
    """One RNN layer for rows ``slots``, TILE at a time: a (N, K) C-contiguous layer input (the
    sgemm calls take raw pointers), ``layer`` its weights (w_i, w_h, b), gates into the ``tile``
    buffers (gi, gh (TILE, G), h (TILE, H)); the new h to out (N, H) and the state rows (h at
    column ``cols[0]``, an LSTM's c at ``cols[1]``), through the BLAS function ``sgemm`` (address,
    whether its integers are 64-bit: ``_find_sgemm``)."""
    w_i, w_h, b = layer
    gi, gh, h = tile
    address, ilp64 = sgemm
    col, ccol = cols
    G, H, K = gi.shape[1], h.shape[1], a.shape[1]
    for t0 in range(0, len(slots), TILE):
        m = min(TILE, len(slots) - t0)
        rows = slots[t0:t0 + m]
        if ilp64:
            _sgemm64(address, m, G, K, a[t0:].ctypes.data, w_i.ctypes.data, gi.ctypes.data)
        else:
            _sgemm32(address, m, G, K, a[t0:].ctypes.data, w_i.ctypes.data, gi.ctypes.data)
        kernels.gather(state, rows, col, h[:m])
        if ilp64:
            _sgemm64(address, m, G, H, h.ctypes.data, w_h.ctypes.data, gh.ctypes.data)
        else:
            _sgemm32(address, m, G, H, h.ctypes.data, w_h.ctypes.data, gh.ctypes.data)
        if lstm:
            kernels.lstm_cell(gi[:m], gh[:m], b, state, rows, col, ccol, out[t0:t0 + m])
        else:
            kernels.gru_cell(gi[:m], gh[:m], b, h[:m], state, rows, col, out[t0:t0 + m])


_layer = kernels.numba.njit(_layer_py, **kernels.OPTIONS) if _SGEMM is not None else None
