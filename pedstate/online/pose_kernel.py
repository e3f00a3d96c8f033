"""One frame's feature groups for N tracks as one compiled pass (numba), ``features.pose`` semantics.

Blocks of ``CHUNK`` tracks are transposed to joint-major rows (x, y, valid: 17 x CHUNK) and every
feature is a loop along tracks that the compiler vectorises, the layout of ``features.pose``'s
``*_rows`` functions. The output is feature-major too, xT (D, N): its transpose is the (N, D)
matrix the network multiplies, which BLAS reads as it is. Computed in float64 from the float32
keypoints; validity is compared in float32, as NumPy compares float32 confidences. A segment's
sin/cos are its direction cosines (-dy / r, dx / r), exact, so only the dynamic angles need
``atan2``. Each slot's previous observation (``prev``, slots x NPREV: 12 distances, then 16 raw
angles, NaN where the feature was missing) is one contiguous row, so a track's history is two cache
lines whatever its slot; it is gathered per block, differenced, and written back. The relative
groups' running means (``ema``, slots x NEMA: position's 20, then the distances' 12) are rows too.
"""

from __future__ import annotations

import math

import numpy as np

from pedstate.features.groups import ALPHA
from pedstate.features.pose import CROSS, HIP_FLOOR, LIMB_JOINTS, MIN_HEIGHT, PAIRS, SEGMENTS
from pedstate.online.kernels import atan2, jit, wrap
from pedstate.tracks.keypoints import J

CHUNK = 64  # tracks per block: its scratch rows stay in L1/L2 (32, 64, 128 measured; 64 best)
NPREV = 28
NEMA = 32  # the running means: relative's 20, then relative_distance's 12
LIMB = np.array(LIMB_JOINTS)
PAIR = np.array(PAIRS)
SEG = np.array(SEGMENTS + CROSS)  # 8 limb segments then 4 cross-limb pairs, the 12 measured directions
ROW = np.array([*range(8), *range(12, 16)])  # their rows among the 16 raw angles (8-11: left-right differences)
LS, RS, LH, RH = J["l_shoulder"], J["r_shoulder"], J["l_hip"], J["r_hip"]


@jit
def step(kp, box, slots, new, thr, prev, ema, cols, F):
    """kp (N, 17, 3) float32, box (N, d_box) float32 (the box group, computed outside), slots (N,),
    new (N,) bool, thr float32, prev (slots, NPREV) and ema (slots, NEMA) float64 read and updated in
    place; cols = [c_pos, c_dist, dynamic distance 0|1, c_ang, c_dyn, c_box, D, c_rel, c_rel_dist], -1
    for an absent group. Writes the features, transposed, to F[:, :N] (F: (D, >= N) float32)."""
    c_pos, c_dist, dyn, c_ang, c_dyn, c_box = cols[0], cols[1], cols[2] > 0, cols[3], cols[4], cols[5]
    c_rel, c_reld = cols[7], cols[8]
    pose = c_pos >= 0 or c_dist >= 0 or c_ang >= 0 or c_dyn >= 0 or c_rel >= 0 or c_reld >= 0
    X, Y, V = np.empty((17, CHUNK)), np.empty((17, CHUNK)), np.empty((17, CHUNK))  # V: 1.0 valid, 0.0 not
    H, IH = np.empty(CHUNK), np.empty(CHUNK)
    DX, DY, SN, CS = np.empty((16, CHUNK)), np.empty((16, CHUNK)), np.empty((16, CHUNK)), np.empty((16, CHUNK))
    OK, ANG, OKD, P = np.empty((16, CHUNK)), np.empty((16, CHUNK)), np.empty((4, CHUNK)), np.empty((NPREV, CHUNK))
    S = np.empty((4, CHUNK))  # the helpers' scratch rows, allocated once
    Fc = np.empty((F.shape[0], CHUNK), np.float32)  # a block's features, contiguous; copied to F once
    for c0 in range(0, len(slots), CHUNK):
        m = min(CHUNK, len(slots) - c0)
        if pose:
            for t in range(m):
                for j in range(17):
                    X[j, t], Y[j, t] = kp[c0 + t, j, 0], kp[c0 + t, j, 1]
                    V[j, t] = 1.0 if kp[c0 + t, j, 2] >= thr else 0.0
            _height(Y, V, H, IH, S, m)
        if c_pos >= 0:
            _position(X, Y, V, IH, S[0], Fc, c_pos, m)
        if c_dist >= 0:
            _distance(X, Y, V, H, IH, OKD, S[0], Fc, c_dist, m)
        if c_rel >= 0:  # the values again, then minus their running mean
            _position(X, Y, V, IH, S[0], Fc, c_rel, m)
            _deviation(Fc, c_rel, 20, ema, 0, slots, new, c0, m)
        if c_reld >= 0:
            _distance(X, Y, V, H, IH, OKD, S[0], Fc, c_reld, m)
            _deviation(Fc, c_reld, 12, ema, 20, slots, new, c0, m)
        if c_ang >= 0 or c_dyn >= 0:
            _directions(X, Y, V, DX, DY, SN, CS, OK, S[0], m)
        if c_ang >= 0:
            for r in range(16):
                for t in range(m):
                    Fc[c_ang + r, t] = SN[r, t] * OK[r, t]
                for t in range(m):
                    Fc[c_ang + 16 + r, t] = CS[r, t] * OK[r, t]
        if c_dyn >= 0:
            for k in range(12):  # raw angles, masked
                r = ROW[k]
                for t in range(m):
                    ANG[r, t] = atan2(DY[r, t], DX[r, t]) * OK[r, t]
            for k in range(4):
                for t in range(m):
                    ANG[8 + k, t] = wrap(ANG[k, t] - ANG[k + 4, t]) * OK[8 + k, t]
        if dyn or c_dyn >= 0:
            for t in range(m):  # each slot's previous frame (one contiguous row); a new track has none
                row = prev[slots[c0 + t]]
                fresh = new[c0 + t]
                for k in range(NPREV):
                    P[k, t] = np.nan if fresh else row[k]
        if dyn:
            for k in range(12):
                for t in range(m):
                    d = Fc[c_dist + k, t] - P[k, t]
                    Fc[c_dist + 12 + k, t] = d if OKD[k % 4, t] > 0.0 and d == d else 0.0  # d is NaN: no previous
            for k in range(12):  # this frame becomes the previous one (P, then prev below)
                for t in range(m):
                    P[k, t] = Fc[c_dist + k, t] if OKD[k % 4, t] > 0.0 else np.nan
        if c_dyn >= 0:
            for r in range(16):
                for t in range(m):
                    d = wrap(ANG[r, t] - P[12 + r, t])
                    Fc[c_dyn + r, t] = d if OK[r, t] > 0.0 and d == d else 0.0
            for r in range(16):
                for t in range(m):
                    P[12 + r, t] = ANG[r, t] if OK[r, t] > 0.0 else np.nan
        if dyn or c_dyn >= 0:  # one row per slot, from P's column (staged above: per-element selects here were slow)
            for t in range(m):
                row = prev[slots[c0 + t]]
                for k in range(NPREV):
                    row[k] = P[k, t]
        if c_box >= 0:
            for k in range(box.shape[1]):
                for t in range(m):
                    Fc[c_box + k, t] = box[c0 + t, k]
        F[:, c0:c0 + m] = Fc[:, :m]


# Each loop below stores to one row: with more, LLVM's alias checks give up and the loop stays scalar.
@jit
def _height(Y, V, H, IH, S, m):
    """H: height of the valid keypoints' box, floored; IH = 1 / H. S: scratch (>= 3, >= m)."""
    top, bottom, cnt = S[0], S[1], S[2]
    for t in range(m):
        top[t], bottom[t], cnt[t] = np.inf, -np.inf, 0.0
    for j in range(17):
        for t in range(m):
            top[t] = min(top[t], Y[j, t] if V[j, t] > 0.0 else np.inf)
        for t in range(m):
            bottom[t] = max(bottom[t], Y[j, t] if V[j, t] > 0.0 else -np.inf)
        for t in range(m):
            cnt[t] += V[j, t]
    for t in range(m):
        H[t] = max(bottom[t] - top[t] if cnt[t] >= 2.0 else 0.0, MIN_HEIGHT)
    for t in range(m):
        IH[t] = 1.0 / H[t]


@jit
def _position(X, Y, V, IH, keep, F, c, m):
    for t in range(m):
        keep[t] = V[LS, t] * V[RS, t] * IH[t]
    for k in range(10):
        j = LIMB[k]
        for t in range(m):
            F[c + 2 * k, t] = (X[j, t] - 0.5 * (X[LS, t] + X[RS, t])) * (V[j, t] * keep[t])
        for t in range(m):
            F[c + 2 * k + 1, t] = (Y[j, t] - 0.5 * (Y[LS, t] + Y[RS, t])) * (V[j, t] * keep[t])


@jit
def _distance(X, Y, V, H, IH, OK, ihip, F, c, m):
    """Pair distances / hip width, dx / H, dy / H; OK[k] the pairs' validity."""
    for t in range(m):
        hx, hy = X[LH, t] - X[RH, t], Y[LH, t] - Y[RH, t]
        ihip[t] = 1.0 / max(math.sqrt(hx * hx + hy * hy) * (V[LH, t] * V[RH, t]), HIP_FLOOR * H[t])
    for k in range(4):
        a, b = PAIR[k, 0], PAIR[k, 1]
        for t in range(m):
            OK[k, t] = V[a, t] * V[b, t]
        for t in range(m):
            dx, dy = X[a, t] - X[b, t], Y[a, t] - Y[b, t]
            F[c + k, t] = math.sqrt(dx * dx + dy * dy) * ihip[t] * OK[k, t]
        for t in range(m):
            F[c + 4 + k, t] = (X[a, t] - X[b, t]) * IH[t] * OK[k, t]
        for t in range(m):
            F[c + 8 + k, t] = (Y[a, t] - Y[b, t]) * IH[t] * OK[k, t]


@jit
def _deviation(F, c, d, ema, e, slots, new, c0, m):
    """F[c:c + d] minus its causal running mean, each slot's kept in ema[slot, e:e + d] (float64, as
    ``FeatureStream`` keeps it); a new track's mean starts at its first value."""
    for t in range(m):
        row = ema[slots[c0 + t]]
        fresh = new[c0 + t]
        for k in range(d):
            x = np.float64(F[c + k, t])
            mu = x if fresh else row[e + k] + ALPHA * (x - row[e + k])
            row[e + k] = mu
            F[c + k, t] = x - mu


@jit
def _directions(X, Y, V, DX, DY, SN, CS, OK, inv, m):
    """The 16 raw angles as direction vectors (DX, DY) and sin/cos, with their validity."""
    for k in range(12):
        a, b, r = SEG[k, 0], SEG[k, 1], ROW[k]
        for t in range(m):
            DX[r, t] = X[b, t] - X[a, t]
        for t in range(m):
            DY[r, t] = Y[a, t] - Y[b, t]  # image y points down
        for t in range(m):
            OK[r, t] = V[a, t] * V[b, t]
        for t in range(m):
            n = math.sqrt(DX[r, t] * DX[r, t] + DY[r, t] * DY[r, t])
            inv[t] = 1.0 / n if n > 0.0 else 0.0
        for t in range(m):
            SN[r, t] = DY[r, t] * inv[t]  # atan2(+-0, +-0) is +-0 or +-pi: sin 0, cos +-1
        for t in range(m):
            CS[r, t] = DX[r, t] * inv[t] if inv[t] > 0.0 else math.copysign(1.0, DX[r, t])
    for k in range(4):  # left minus right: sin/cos of a difference
        for t in range(m):
            OK[8 + k, t] = OK[k, t] * OK[k + 4, t]
        for t in range(m):
            SN[8 + k, t] = SN[k, t] * CS[k + 4, t] - CS[k, t] * SN[k + 4, t]
        for t in range(m):
            CS[8 + k, t] = CS[k, t] * CS[k + 4, t] + SN[k, t] * SN[k + 4, t]
