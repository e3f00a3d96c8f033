"""The whole per-frame step as one torch module, exported as one ONNX graph: keypoints, boxes and
each track's carried state in, p_walking and the new state out. Nothing is computed outside it.

Inputs (N tracks, N dynamic; only those the groups read are graph inputs):
  keypoints  (N, 17, 3) float32  COCO-17 x, y, confidence (finite; a missing joint has confidence 0)
  boxes      (N, 4) float32      xyxy (the box group)
  ego        (N,) int64          ego-vehicle state codes, -1 unknown (the box group)
  image_width (1,) float64       the camera image's width in pixels (the box and drift groups)
  state      (N, S) float32      the recurrent state (``step.StepModule``'s layout)
  history    (N, K) float64      the feature history (``history_layout``)
Outputs: p_walking (N,), state_out (N, S), history_out (N, K).

A track's first frame starts from all-zero state and history rows; after each frame the caller
keeps the two ``*_out`` rows for the track's next frame (a frame where the track is absent passes
nothing and changes nothing). So every track's carried state is two plain arrays and the "is this
a new track" flag is the zero row itself: every validity flag and frame counter in the history is
0 there (the relative groups' running means start at their first frame's values, where their
frame count is 0). Features are computed as ``features.pose`` (float32), ``features.scale``,
``features.drift`` and ``features.box`` (float64) compute them; the parity tests hold the graph to
``OnlineEstimator``.

Example:
    >>> from pedstate.features import FeatureConfig, group_dims
    >>> from pedstate.model import MotionStateNet
    >>> cfg = FeatureConfig(groups=["position", "scale"])
    >>> g = FrameStep(MotionStateNet(group_dims(cfg)), cfg)
    >>> p, s, h = g(torch.zeros(2, 17, 3), torch.zeros(2, 4), torch.full((2,), -1), torch.zeros(2, 64),
    ...             torch.zeros(2, g.history_size, dtype=torch.float64))
    >>> p.shape, s.shape, h.shape, [name for name, _, _ in g.layout]
    (torch.Size([2]), torch.Size([2, 64]), torch.Size([2, 63]), ['scale_seen', 'scale_log_length', 'scale_ok'])
"""

from __future__ import annotations

import io
import math
import warnings

import torch
from torch import nn

from pedstate.features import FeatureConfig, box, drift, pose, scale
from pedstate.features.groups import AGE, ALPHA, POSE_GROUPS, group_dims
from pedstate.online.step import fold_weights, state_size
from pedstate.tracks.keypoints import J, NUM_JOINTS

PI = math.pi
POSE_PARTS = ("distance_prev", "distance_prev_ok", "angle_prev", "angle_prev_ok")  # float32 values, first in the row
L_SCALE = max(scale.LAGS) + 1  # forward-filled log lengths kept: this frame and the 30 before (drift: the same)
# each relative group's values, in the order the pose block holds them (distance, then position)
RELATIVE = {"relative_distance": "distance", "relative": "position"}


def computed(groups: list[str]) -> list[str]:
    """The groups whose values the graph computes: those in use and the relative groups' values."""
    return list(groups) + [v for g, v in RELATIVE.items() if g in groups and v not in groups]


def history_layout(cfg: FeatureConfig, groups: list[str]) -> list[tuple[str, int, int]]:
    """(name, start, end) of each part of a track's history row, for the groups in use.

    The pose groups' parts come first, their values then their validity flags, as the graph
    computes them in one block each (``angle_prev``: the 12 raw angles, then the 4 differences
    of segment angles unwrapped; the dynamic group wraps the change). The relative groups keep
    their frame count and the running means of their values (float64), the 12 distances' then the
    20 positions', one block as the pose block holds the values. Scale and drift keep their frame
    count and their last 31 forward-filled signals with validity flags; age its frame count.

    >>> history_layout(FeatureConfig(groups=["angle_dynamic"]), ["angle_dynamic"])
    [('angle_prev', 0, 16), ('angle_prev_ok', 16, 32)]
    """
    values, flags = [], []
    if "angle_dynamic" in groups:
        values, flags = [("angle_prev", 16)], [("angle_prev_ok", 16)]
    if cfg.dynamic and "distance" in groups:
        values, flags = values + [("distance_prev", 12)], flags + [("distance_prev_ok", 12)]
    parts = values + flags
    if "scale" in groups:
        parts += [("scale_seen", 1), ("scale_log_length", L_SCALE), ("scale_ok", L_SCALE)]
    if "drift" in groups:  # x, y, log length of the body's centre, k frames back at 3k, 3k + 1, 3k + 2
        parts += [("drift_seen", 1), ("drift_signals", 3 * L_SCALE), ("drift_ok", L_SCALE)]
    relative = [g for g in RELATIVE if g in groups]
    if relative:
        parts += [("relative_seen", 1), ("relative_mean", sum(group_dims(cfg)[g] for g in relative))]
    if "age" in groups:  # its own count: the other groups' counts are there only with those groups
        parts += [("age_seen", 1)]
    if "box" in groups:
        parts += [("box_seen", 1), ("box_previous", 5), ("box_signals", box.HIST * box.NUM_SIGNALS),
                  ("box_band_energy", box.ENERGY * 5 * len(box.BANDS))]
    out, start = [], 0
    for name, size in parts:
        out.append((name, start, start + size))
        start += size
    return out


class FoldedStep(nn.Module):
    """The network's eval-mode step on ``step.fold_weights``' weights, written out as Gemms and
    elementwise ops: a few large kernels (ONNX Runtime's GRU/LSTM ops are slow on many rows of
    one step), the layout of ``step.StepModule`` (same state, same p_walking to float rounding).
    ONNX Runtime pays per node: each gate is one Gemm with its bias and its sigmoid or tanh fused
    in (no Split, no separate activation pass, and none of the fused GRU matrix's zero blocks).

    ``rows``: the embedding matrix's row for each input column, -1 for a column it ignores (the
    frame graph orders its feature columns as it computes them, not in the groups' order).

    Example:
        >>> from pedstate.model import MotionStateNet
        >>> from pedstate.online.step import StepModule
        >>> net = MotionStateNet({"position": 20, "box": 5}, rnn="lstm").eval()
        >>> x, s = torch.randn(3, 25), torch.randn(3, 128)
        >>> a, b = FoldedStep(net)(x, s), StepModule(net)(x, s)
        >>> bool(torch.allclose(a[0], b[0], atol=1e-6) and torch.allclose(a[1], b[1], atol=1e-6))
        True
    """

    def __init__(self, net, rows: list[int] | None = None):
        super().__init__()
        w = {k: torch.from_numpy(v) for k, v in fold_weights(net).items()}
        self.dims = list(net.config.group_dims.values())
        self.layers, self.hidden = L, H = net.config.num_layers, net.config.hidden_size
        self.lstm = net.config.rnn == "lstm"
        if rows is not None:
            idx = torch.tensor(rows)
            emb = torch.zeros(len(rows), w["emb_w"].shape[1])
            emb[idx >= 0] = w["emb_w"][idx[idx >= 0]]
            w["emb_w"] = emb
        self.register_buffer("emb_w", w["emb_w"])
        self.register_buffer("emb_b", w["emb_b"])
        self.register_buffer("head_w", w["head_w"][:, None].contiguous())
        self.register_buffer("head_b", w["head_b"].reshape(1))
        for l in range(L):
            W, b = w[f"rnn_w{l}"], w[f"rnn_b{l}"]
            E = W.shape[0] - H
            if self.lstm:  # gates i, f, g, o of [x, h]
                gates = {n: (W[:, k * H:(k + 1) * H], b[k * H:(k + 1) * H]) for k, n in enumerate("ifgo")}
            else:  # r and z of [x, h]; n's input part of x, its hidden part of h (r gates only the latter)
                gates = {"r": (W[:, :H], b[:H]), "z": (W[:, H:2 * H], b[H:2 * H]),
                         "ni": (W[:E, 2 * H:3 * H], b[2 * H:3 * H]), "nh": (W[E:, 3 * H:], b[3 * H:])}
            for n, (gw, gb) in gates.items():
                self.register_buffer(f"w{n}{l}", gw.contiguous())
                self.register_buffer(f"b{n}{l}", gb.contiguous())

    def _gate(self, name, l, x):
        return torch.addmm(getattr(self, f"b{name}{l}"), x, getattr(self, f"w{name}{l}"))

    def forward(self, x: torch.Tensor, state: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        H, L = self.hidden, self.layers
        inp = torch.tanh(torch.addmm(self.emb_b, x, self.emb_w))
        rows = torch.split(state, H, dim=1) if state.shape[1] > H else (state,)  # h of each layer, then c
        hs, cs = [], []
        for l in range(L):
            h = rows[l]
            xh = torch.cat([inp, h], dim=1)
            if self.lstm:
                c = torch.sigmoid(self._gate("f", l, xh)) * rows[L + l] + \
                    torch.sigmoid(self._gate("i", l, xh)) * torch.tanh(self._gate("g", l, xh))
                h = torch.sigmoid(self._gate("o", l, xh)) * torch.tanh(c)
                cs.append(c)
            else:
                r, z = torch.sigmoid(self._gate("r", l, xh)), torch.sigmoid(self._gate("z", l, xh))
                n = torch.tanh(self._gate("ni", l, inp) + r * self._gate("nh", l, h))
                h = n + z * (h - n)
            hs.append(h)
            inp = h
        # the folded head is divided by the temperature already
        p = torch.sigmoid(torch.addmm(self.head_b, inp, self.head_w)).reshape(-1)
        out = hs + cs
        return p, torch.cat(out, dim=1) if len(out) > 1 else out[0]


# The pose groups' features are computed as few wide tensors: ONNX Runtime's cost is mostly per node
# (~0.6 us each at one pedestrian), so each step works on every column that needs it at once, and the
# columns come in the order they are computed; FoldedStep's embedding rows follow that order.
POS = [(j, c) for j in pose.LIMB_JOINTS for c in (0, 1)]  # limb joint - neck, x0 y0 x1 y1 ...
SEG = [(a, b) for a, b in pose.SEGMENTS]
ANGLE_SETS = SEG + list(pose.CROSS) + [SEG[k] + SEG[k + 4] for k in range(4)]  # joints of the graph's 16 angles
# The graph's angles are the 8 segments, the 4 cross-limb pairs, the 4 segment differences; the
# groups' order is segments, differences, cross pairs.
ANGLE_ORDER = list(range(8)) + [12, 13, 14, 15] + [8, 9, 10, 11]
BIG = 1e30  # beyond any coordinate (they are clipped to 1e6): the masked-out joints of the height's max


def _linear_map(groups: list[str]) -> tuple[torch.Tensor, dict[str, int]]:
    """(51, M) float32 and its blocks' widths in order: keypoints (N, 51) @ it = every coordinate
    difference the pose groups use (all linear in the keypoints), split into those blocks."""
    cols, blocks = [], {}
    ls, rs = J["l_shoulder"], J["r_shoulder"]
    hips = (J["l_hip"], J["r_hip"])

    def block(name, entries):
        blocks[name] = len(entries)
        cols.extend(entries)

    neck = lambda c: {(ls, c): -0.5, (rs, c): -0.5}  # noqa: E731
    diff = lambda a, b, c: {(a, c): 1.0, (b, c): -1.0}  # noqa: E731
    conf = [{(j, 2): 1.0} for j in range(NUM_JOINTS)]  # exact: 1 x c plus zeros
    block("conf2", conf + conf)  # twice: one comparison gives the validity product's rows and the height's mask
    if "position" in groups or "distance" in groups:
        block("ymp", [{(j, 1): 1.0} for j in range(NUM_JOINTS)] + [{(j, 1): -1.0} for j in range(NUM_JOINTS)])
    if "distance" in groups:  # x of the 4 pairs and the hips, then y: one norm over the pairs
        block("norm", [diff(a, b, c) for c in (0, 1) for a, b in [*pose.PAIRS, hips]])
    scaled = [diff(a, b, c) for c in (0, 1) for a, b in pose.PAIRS] if "distance" in groups else []
    scaled += [{(j, c): 1.0, **neck(c)} for j, c in POS] if "position" in groups else []
    if scaled:  # divided by the height together
        block("scaled", scaled)
    if "angle" in groups or "angle_dynamic" in groups:
        block("dir_x", [diff(b, a, 0) for a, b in SEG + list(pose.CROSS)])  # x_b - x_a
        block("dir_y", [diff(a, b, 1) for a, b in SEG + list(pose.CROSS)])  # -(y_b - y_a): image y points down
    A = torch.zeros(NUM_JOINTS * 3, len(cols))
    for k, entry in enumerate(cols):
        for (j, c), w in entry.items():
            A[3 * j + c, k] += w
    return A, blocks


class PoseColumns:
    """The pose features' columns in the graph's order: which joints each needs, and which column of
    the network's input (the groups' order) it is. ``width``: the masked block; ``dynamic``: its
    first columns that the dynamic groups difference (angles, then distances)."""

    def __init__(self, cfg: FeatureConfig, groups: list[str]):
        offset = dict(zip(groups, torch.cumsum(torch.tensor([0, *[group_dims(cfg)[g] for g in groups]]), 0).tolist()))
        pairs = [(a, b) for a, b in pose.PAIRS]
        ls, rs = J["l_shoulder"], J["r_shoulder"]
        self.sets, self.rows = [], []  # per column: its joints, its input column (-1: none)

        def add(sets, rows):
            self.sets += sets
            self.rows += rows

        ad, dist, angle = "angle_dynamic" in groups, "distance" in groups, "angle" in groups
        # a group's columns: its input columns, or none (-1) where only a relative group reads them
        cols = lambda g, start, n: [offset[g] + start + i for i in range(n)] if g in groups else [-1] * n  # noqa: E731
        self.start = {}  # where the values of distance and position begin in the block (side by side)
        if ad:
            add(ANGLE_SETS, [-1] * 16)  # the angles themselves are no feature: their change is
        if "distance" in computed(groups):
            self.start["distance"] = len(self.sets)
            add(pairs, cols("distance", 0, 4))  # pair width / hip width
            add(pairs + pairs, cols("distance", 4, 8))  # pair dx, dy / height
        if "position" in computed(groups):
            self.start["position"] = len(self.sets)
            add([(j, ls, rs) for j, _ in POS], cols("position", 0, 20))
        if angle:
            add(ANGLE_SETS, [offset["angle"] + i for i in ANGLE_ORDER])  # sin
            add(ANGLE_SETS, [offset["angle"] + 16 + i for i in ANGLE_ORDER])  # cos
        self.width = len(self.sets)
        dyn_dist = dist and cfg.dynamic
        self.dynamic = 16 * ad + 12 * dyn_dist
        self.dynamic_rows = ([offset["angle_dynamic"] + i for i in ANGLE_ORDER] if ad else []) + \
            ([offset["distance"] + 12 + i for i in range(12)] if dyn_dist else [])
        # the dynamic columns' wrap: angles by whole turns, distances not at all
        self.turns = torch.tensor([1 / (2 * PI)] * 16 * ad + [0.0] * 12 * dyn_dist)
        self.period = torch.tensor([2 * PI] * 16 * ad + [0.0] * 12 * dyn_dist)

    def validity(self, hips: bool) -> tuple[torch.Tensor, torch.Tensor, list[int]]:
        """(34, M) 0/1 and (M,) biases: relu(valid joints twice (N, 34) @ it + bias) = 1 where all of a
        column's joints are valid, else 0; columns: the dynamic block's flags again (stored in the
        history), every column's flags, the hips' flag if ``hips``."""
        sets = self.sets[:self.dynamic] + self.sets + ([(J["l_hip"], J["r_hip"])] if hips else [])
        B = torch.zeros(2 * NUM_JOINTS, len(sets))
        for k, joints in enumerate(sets):
            B[list(joints), k] = 1.0
        return B, 1.0 - B.sum(dim=0), [self.dynamic] * (self.dynamic > 0) + [self.width] + [1] * hips


class FrameStep(nn.Module):
    """One frame of N tracks: features of the groups, then the network's step."""

    def __init__(self, net, cfg: FeatureConfig, groups: list[str] | None = None):
        super().__init__()
        self.cfg = cfg
        self.groups = list(groups or net.config.group_dims)
        dims = group_dims(cfg)
        if [dims[g] for g in self.groups] != list(net.config.group_dims.values()):
            raise ValueError(f"the network's inputs {list(net.config.group_dims.values())} are not the groups "
                             f"{self.groups} of {cfg}")
        self.cols = PoseColumns(cfg, self.groups)
        offset = dict(zip(self.groups, torch.cumsum(torch.tensor([0, *[dims[g] for g in self.groups]]), 0).tolist()))
        # the input's columns: the pose block, its dynamic columns, scale, drift, box and age in the groups'
        # order, then the relative groups (one block: their values lie side by side in the pose block)
        self.relative = [g for g in RELATIVE if g in self.groups]
        self.tail = [g for g in self.groups if g in ("scale", "drift", "box", "age")]
        self.tail += ["relative"] * bool(self.relative)
        rows = self.cols.rows + self.cols.dynamic_rows + [offset[g] + i for g in self.tail if g != "relative"
                                                          for i in range(dims[g])]
        rows += [offset[g] + i for g in self.relative for i in range(dims[g])]
        self.step = FoldedStep(net, rows)
        self.computed = computed(self.groups)
        A, self.lin = _linear_map(self.computed)
        B, bias, self.ok_split = self.cols.validity("distance" in self.computed)
        self.register_buffer("A", A)
        self.register_buffer("B", B)
        self.register_buffer("ok_bias", bias)
        # diagonal, so that each step of the wrap with its constant is one Gemm
        self.register_buffer("turns", torch.diag(self.cols.turns))
        self.register_buffer("period", -torch.diag(self.cols.period))
        P = torch.zeros(12, 16)  # the 12 raw angles -> those and the 4 segment differences
        P[range(12), range(12)] = 1.0
        P[range(4), range(12, 16)] = 1.0
        P[range(4, 8), range(12, 16)] = -1.0
        self.register_buffer("P", P)
        self.register_buffer("one_half", torch.tensor([0.5]))
        self.register_buffer("lags", torch.tensor([list(map(float, scale.LAGS))], dtype=torch.float64))
        # the body segment's differences (float64), and the neck where drift needs the segment's midpoint
        S = torch.zeros(NUM_JOINTS * 3, 7 if "drift" in self.groups else 5, dtype=torch.float64)
        ls, rs, la, ra = scale.SHOULDERS + scale.ANKLES
        for col, (ankle, c) in enumerate([(la, 0), (la, 1), (ra, 0), (ra, 1)]):
            S[3 * ankle + c, col], S[3 * ls + c, col], S[3 * rs + c, col] = 1.0, -0.5, -0.5
        S[3 * la + 1, 4], S[3 * ra + 1, 4] = 1.0, -1.0
        self.register_buffer("S", S)
        if "drift" in self.groups:
            S[3 * ls, 5], S[3 * rs, 5], S[3 * ls + 1, 6], S[3 * rs + 1, 6] = 0.5, 0.5, 0.5, 0.5
            self._drift_constants()
        self.layout = history_layout(cfg, self.groups)
        self.slices = {name: (a, b) for name, a, b in self.layout}
        self.history_size = self.layout[-1][2] if self.layout else 0
        self.state_size = state_size(net.hparams())
        self.thr = float(cfg.conf_threshold)
        self.eval()

    def _drift_constants(self):
        """The drift group's gather (lag k's span -> 3 span + c: its x, y in columns 2k, 2k + 1, its
        log length in 2 lags + k) and the 0/1 matrices that spread values to those x, y columns."""
        nl = len(scale.LAGS)
        E, pairs, xy = (torch.zeros(r, c, dtype=torch.float64) for r, c in ((nl, 3 * nl), (nl, 2 * nl), (3, 2 * nl)))
        for k in range(nl):
            E[k, [2 * k, 2 * k + 1, 2 * nl + k]] = 3.0
            pairs[k, [2 * k, 2 * k + 1]] = 1.0  # a lag's value to its x and y columns
        xy[0, 0::2], xy[1, 1::2] = 1.0, 1.0  # (x, y, log length) to each lag's x, y
        self.register_buffer("E", E)
        self.register_buffer("coords", torch.tensor([0.0, 1.0] * nl + [2.0] * nl, dtype=torch.float64))
        self.register_buffer("pairs", pairs)
        self.register_buffer("xy", xy)
        self.register_buffer("centre", torch.tensor([[0.5, drift.HORIZON] * nl], dtype=torch.float64))  # x W

    @property
    def inputs(self) -> list[str]:
        """The graph's input names, in order."""
        pose_in, boxed = any(g in POSE_GROUPS for g in self.groups), "box" in self.groups
        width = boxed or "drift" in self.groups  # the image's width: where the box and the drift group read it
        return [*(["keypoints"] if pose_in else []), *(["boxes", "ego"] if boxed else []),
                *(["image_width"] if width else []), "state", *(["history"] if self.history_size else [])]

    def _h(self, history, name):
        a, b = self.slices[name]
        return history[:, a:b]

    def _parts(self, history, first, last):
        """The history from part ``first`` to part ``last``: the whole tensor (no slice node) where they span it."""
        a, b = self.slices[first][0], self.slices[last][1]
        return history if (a, b) == (0, self.history_size) else history[:, a:b]

    def forward(self, keypoints, boxes, ego, state, history, image_width=None):
        feats, new_hist = {}, {}
        vb = None
        if any(g in POSE_GROUPS for g in self.groups):
            vb = self._pose(keypoints, history, feats, new_hist)
        if "scale" in self.groups or "drift" in self.groups:
            body = self._body(keypoints, vb)
            if "scale" in self.groups:
                self._scale(*body[:2], history, feats, new_hist)
            if "drift" in self.groups:
                self._drift(*body, history, image_width, feats, new_hist)
        if self.relative:
            self._relative(feats["pose"], history, feats, new_hist)
        if "box" in self.groups:
            self._box(boxes, ego, history, image_width, feats, new_hist)
        if "age" in self.groups:
            self._age(history, feats, new_hist)
        x = torch.cat([feats[g] for g in (["pose"] if self.cols.width else []) + self.tail], dim=1)
        p, state_out = self.step(x, state)
        parts = [new_hist["pose"]] if self.cols.dynamic else []
        parts += [new_hist[name] for name, _, _ in self.layout if name not in POSE_PARTS]
        hist_out = (torch.cat(parts, dim=1) if len(parts) > 1 else parts[0]) if parts else history
        return p, state_out, hist_out

    def _angles(self, dx, dy):
        """atan2(dy, dx) of the 12 directions (as ``torch.atan2`` exports it, and 0 at (0, 0) as NumPy
        has it: 0 / 0 is NaN), then those 12 and the 4 segment differences, unwrapped."""
        t = torch.atan(dy / dx)
        t = torch.where(torch.isnan(t), 0.0, t)
        s = t + torch.where(dx < 0, torch.where(dy > 0, PI, -PI), 0.0)
        return s @ self.P

    def _pose(self, kp, history, feats, new_hist):
        """The pose groups' block (``PoseColumns`` order) into ``feats["pose"]``; returns the valid joints."""
        n, g, cols = kp.shape[0], self.computed, self.cols
        blk = dict(zip(self.lin, torch.split(kp.reshape(n, NUM_JOINTS * 3) @ self.A, list(self.lin.values()), dim=1)))
        vb2 = blk["conf2"] >= self.thr
        if not cols.width:  # the scale group alone
            return vb2[:, :NUM_JOINTS]
        ok = torch.split(torch.relu(torch.addmm(self.ok_bias, vb2.to(torch.float32), self.B)), self.ok_split, dim=1)
        ok = dict(zip(["dynamic"] * (cols.dynamic > 0) + ["all"] + ["hips"] * ("distance" in g), ok))
        if "position" in g or "distance" in g:
            # max y + max -y over the valid joints: bottom - top; < 2 valid joints give 0 or -2 BIG, so H = MIN_HEIGHT
            h = torch.where(vb2, blk["ymp"], -BIG).reshape(n, 2, NUM_JOINTS).amax(dim=2).sum(dim=1, keepdim=True)
            H = torch.clamp(h, min=pose.MIN_HEIGHT)
        parts = []
        if "angle" in g or "angle_dynamic" in g:
            ang = self._angles(blk["dir_x"], blk["dir_y"])
            if "angle_dynamic" in g:
                parts.append(ang)
        if "distance" in g:
            norms = torch.linalg.vector_norm(blk["norm"].reshape(n, 2, 5), dim=1)  # the 4 pairs, then the hips
            pair, hip = torch.split(norms, [4, 1], dim=1)
            parts.append(pair / torch.maximum(hip * ok["hips"], pose.HIP_FLOOR * H))
        if "scaled" in blk:
            parts.append(blk["scaled"] / H)
        if "angle" in g:
            parts += [torch.sin(ang), torch.cos(ang)]
        masked = torch.cat(parts, dim=1) * ok["all"]
        if not cols.dynamic:
            feats["pose"] = masked
            return vb2[:, :NUM_JOINTS]
        k = cols.dynamic
        cur = torch.split(masked, [k, cols.width - k], dim=1)[0] if cols.width > k else masked
        prev = (history if history.shape[1] == 2 * k else history[:, :2 * k]).to(torch.float32)
        prev, prev_ok = torch.split(prev, k, dim=1)
        d = cur - prev
        # pose.wrap for the angles, any number of turns: d - 2 pi floor(d / 2 pi + 1/2), two Gemms and a Floor
        d = torch.addmm(d, torch.floor(torch.addmm(self.one_half, d, self.turns)), self.period)
        feats["pose"] = torch.cat([masked, d * (ok["dynamic"] * prev_ok)], dim=1)
        new_hist["pose"] = torch.cat([cur, ok["dynamic"]], dim=1).double()
        return vb2[:, :NUM_JOINTS]

    def _body(self, kp, vb):
        """The neck-to-lower-ankle segment (float64, as ``scale.log_body_length`` and
        ``drift.body_centre``): whether it is seen, its log length, and with drift its midpoint."""
        n = kp.shape[0]
        # one float64 product: left ankle - neck (x, y), right ankle - neck (x, y), left y - right y[, neck]
        prod = kp.reshape(n, NUM_JOINTS * 3).double() @ self.S
        dl, dr, dy, *neck = torch.split(prod, [2, 2, 1] + [2] * (prod.shape[1] > 5), dim=1)
        vls, vrs, vla, vra = torch.split(vb[:, list(scale.SHOULDERS + scale.ANKLES)], 1, dim=1)
        left_lower = vla & (~vra | (dy >= 0))  # argmax: the left one on ties
        d = torch.where(left_lower, dl, dr)
        length = torch.linalg.vector_norm(d, dim=1, keepdim=True)
        ok = vls & vrs & (vla | vra) & (length >= 1.0)
        lt = torch.log(torch.clamp(length, min=1.0))
        return (ok, lt, neck[0] + 0.5 * d) if neck else (ok, lt)

    def _scale(self, ok, lt, history, feats, new_hist):
        part = self._parts(history, "scale_seen", "scale_ok")
        seen, v0, vals, _, o0, oks, _ = torch.split(part, [1, 1, L_SCALE - 2, 1, 1, L_SCALE - 2, 1], dim=1)
        now_ok = ok | (o0 > 0)
        now = torch.where(ok, lt, v0)  # carried forward where not seen
        vals = torch.cat([now, v0, vals], dim=1)  # index k: k frames back
        oks = torch.cat([now_ok.double(), o0, oks], dim=1)
        span = torch.minimum(seen, self.lags)  # every lag at once: a node per step, not per step and lag
        back = torch.gather(vals, 1, span.long())
        back_ok = torch.gather(oks, 1, span.long()) > 0
        r = torch.clamp((now - back) / torch.clamp(span, min=1.0) * scale.FPS, -scale.LIMIT, scale.LIMIT)
        feats["scale"] = torch.where(now_ok & back_ok, r, 0.0).to(torch.float32)
        new_hist["scale_seen"], new_hist["scale_log_length"], new_hist["scale_ok"] = seen + 1, vals, oks

    def _drift(self, ok, lt, mid, history, image_width, feats, new_hist):
        """``drift.DriftStream``'s step: the centre's image velocity less the car's forward flow about
        (W / 2, HORIZON W), per body length a second, over each lag (float64)."""
        W = image_width.double().reshape(1, 1)
        part = self._parts(history, "drift_seen", "drift_ok")
        seen, s0, sig, _, o0, oks, _ = torch.split(part, [1, 3, 3 * (L_SCALE - 2), 3, 1, L_SCALE - 2, 1], dim=1)
        now_ok = ok | (o0 > 0)
        now = torch.where(ok, torch.cat([mid, lt], dim=1), s0)  # carried forward where not seen
        sig = torch.cat([now, s0, sig], dim=1)  # 3k + c: k frames back
        oks = torch.cat([now_ok.double(), o0, oks], dim=1)
        # 2D throughout (ONNX Runtime pays per node): each lag's x, y side by side, then the 3 log lengths
        span = torch.minimum(seen, self.lags)
        back = torch.gather(sig, 1, torch.addmm(self.coords, span, self.E).long())
        back_xy, back_lt = torch.split(back, [2 * len(scale.LAGS), len(scale.LAGS)], dim=1)
        back_ok = (torch.gather(oks, 1, span.long()) @ self.pairs > 0) & now_ok
        span = torch.clamp(span, min=1.0)
        now_xy, now_lt = now @ self.xy, now[:, 2:]
        v = (now_xy - back_xy) / (span @ self.pairs)
        flow = (now_xy - W * self.centre) * (((now_lt - back_lt) / span) @ self.pairs)
        r = torch.clamp((v - flow) / torch.exp(now_lt) * scale.FPS, -scale.LIMIT, scale.LIMIT)
        feats["drift"] = torch.where(back_ok, r, 0.0).to(torch.float32)
        new_hist["drift_seen"], new_hist["drift_signals"], new_hist["drift_ok"] = seen + 1, sig, oks

    def _relative(self, block, history, feats, new_hist):
        """The relative groups' values in the pose block minus their running means (float64, as
        ``groups.running_deviation``); a track's first frame (``seen`` 0) starts the means at its values."""
        a, b = self.slices["relative_mean"]
        start = self.cols.start[RELATIVE[self.relative[0]]]
        x = block[:, start:start + b - a].double()
        seen, m = self._h(history, "relative_seen"), self._h(history, "relative_mean")
        m = torch.where(seen > 0, m + ALPHA * (x - m), x)
        feats["relative"] = (x - m).to(torch.float32)
        new_hist["relative_seen"], new_hist["relative_mean"] = seen + 1, m

    def _age(self, history, feats, new_hist):
        """``groups.track_age``: a first frame (count 0), and the count up to ``AGE`` over ``AGE``."""
        seen = self._h(history, "age_seen")
        age = torch.cat([(seen == 0).double(), torch.clamp(seen, max=float(AGE)) / AGE], dim=1)
        feats["age"] = age.to(torch.float32)
        new_hist["age_seen"] = seen + 1

    def _box(self, boxes, ego, history, image_width, feats, new_hist):
        b = boxes.double()
        W = image_width.double().reshape(1, 1)
        w = torch.clamp(b[:, 2:3] - b[:, 0:1], min=1.0)
        h = torch.clamp(b[:, 3:4] - b[:, 1:2], min=1.0)
        logh = torch.log(h)
        cur = torch.cat([0.5 * (b[:, 0:1] + b[:, 2:3]), 0.5 * (b[:, 1:2] + b[:, 3:4]), logh], dim=1)
        margin = torch.clamp(torch.minimum(b[:, 0:1], W - b[:, 2:3]) / h, 0.0, 1.0)
        shape = torch.cat([torch.log(w), logh, w / h, margin], dim=1)
        seen = self._h(history, "box_seen")
        prev = self._h(history, "box_previous")
        first = seen == 0
        scale_h = torch.exp(cur[:, 2:3])
        vel = cur - prev[:, :3]
        vel = torch.cat([vel[:, :2] / scale_h, vel[:, 2:3]], dim=1)
        vel = torch.where(first, 0.0, vel)
        pos = prev[:, 3:5] + vel[:, :2]  # a first frame's previous row is zero
        centre = torch.cat([0.5 * W, box.HORIZON * W], dim=1)
        r = vel[:, :2] - (cur[:, :2] - centre) * vel[:, 2:3] / scale_h
        sig = torch.cat([vel, shape[:, :3], pos, r, torch.abs(r), shape[:, 2:3] ** 2, torch.abs(vel[:, 0:1]),
                         (shape[:, 3:4] < box.EDGE).double()], dim=1)
        n_sig, n_band = box.NUM_SIGNALS, 5 * len(box.BANDS)
        past = self._h(history, "box_signals").reshape(-1, box.HIST, n_sig)
        sigs = torch.cat([sig[:, None], past[:, :-1]], dim=1)  # index k: k frames back; zero before the first
        csum = torch.cumsum(sigs, dim=1)
        t1 = seen + 1
        means = {Wn: csum[:, Wn - 1] / torch.clamp(t1, max=float(Wn)) for Wn in box.LEVEL1}
        band = torch.cat([means[a][:, 3:8] - means[c][:, 3:8] for a, c in box.BANDS], dim=1)
        past_e = self._h(history, "box_band_energy").reshape(-1, box.ENERGY, n_band)
        energies = torch.cat([(band * band)[:, None], past_e[:, :-1]], dim=1)
        energy = energies.sum(dim=1) / torch.clamp(t1, max=float(box.ENERGY))
        code = torch.where(ego < 0, torch.full_like(ego, box.NUM_EGO - 1), ego)
        onehot = (code[:, None] == torch.arange(box.NUM_EGO)[None]).double()
        short, long = means[box.SMOOTH[0]], means[box.SMOOTH[1]]
        aspect = shape[:, 2:3]
        std = [torch.sqrt(torch.clamp(means[Wn][:, 12:13] - means[Wn][:, 5:6] ** 2, min=0.0) + 1e-6)
               for Wn in box.ASPECT_STD]
        slow = [torch.cat([means[Wn][:, 0:1], torch.abs(means[Wn][:, 0:1]), means[Wn][:, 2:3], means[Wn][:, 13:14]],
                          dim=1) for Wn in box.LONG]
        feats["box"] = torch.cat([
            onehot, vel, short[:, :3], long[:, :3],
            short[:, 8:10], long[:, 8:10], torch.abs(short[:, 8:10]), torch.abs(long[:, 8:10]), torch.abs(long[:, :2]),
            long[:, 10:12], aspect, aspect - means[box.ENERGY][:, 5:6],
            torch.log(energy + 1e-6), torch.clamp(t1, max=float(box.ENERGY)) / box.ENERGY,
            *[means[Wn][:, 5:6] for Wn in box.ASPECT_MEAN], *std, shape[:, 3:4], means[box.EDGE_WINDOW][:, 14:15],
            *slow, *[torch.clamp(t1, max=float(A)) / A for A in box.AGES[1:]],
        ], dim=1).to(torch.float32)  # fmt: skip
        new_hist["box_seen"], new_hist["box_previous"] = t1, torch.cat([cur, pos], dim=1)
        new_hist["box_signals"] = sigs.reshape(-1, box.HIST * n_sig)
        new_hist["box_band_energy"] = energies.reshape(-1, box.ENERGY * n_band)


class _Exported(nn.Module):
    """FrameStep with exactly the graph's inputs, in ``FrameStep.inputs`` order."""

    def __init__(self, step: FrameStep):
        super().__init__()
        self.frame, self.names = step, step.inputs

    def forward(self, *args):
        a = dict(zip(self.names, args))
        n = a["state"].shape[0]
        return self.frame(a.get("keypoints"), a.get("boxes"), a.get("ego"), a["state"],
                          a.get("history", torch.zeros(n, 0, dtype=torch.float64)), a.get("image_width"))


def to_onnx(net, cfg: FeatureConfig, groups: list[str] | None = None, opset: int = 17) -> bytes:
    """The frame graph of ``net`` with features ``cfg`` as ONNX bytes (inputs: ``FrameStep.inputs``)."""
    return step_to_onnx(FrameStep(net, cfg, groups), opset)


def step_to_onnx(step: FrameStep, opset: int = 17) -> bytes:
    """A built ``FrameStep`` as ONNX bytes."""
    n = 2
    dummy = {"keypoints": torch.rand(n, 17, 3) * 100, "boxes": torch.tensor([[10.0, 10, 50, 110]] * n),
             "ego": torch.full((n,), -1), "image_width": torch.tensor([1920.0], dtype=torch.float64),
             "state": torch.zeros(n, step.state_size),
             "history": torch.zeros(n, step.history_size, dtype=torch.float64)}
    names = step.inputs
    axes = {k: {0: "n"} for k in [*names, "p_walking", "state_out", "history_out"] if k != "image_width"}
    buf = io.BytesIO()
    # In eval mode: the exporter restores the mode it found, which must leave the net in eval.
    with warnings.catch_warnings():  # the exporter's notes (legacy exporter, nn.GRU's shape checks)
        warnings.simplefilter("ignore")
        torch.onnx.export(_Exported(step).eval(), tuple(dummy[k] for k in names), buf, dynamo=False, opset_version=opset,
                          input_names=names, output_names=["p_walking", "state_out", "history_out"],
                          dynamic_axes=axes)
    return buf.getvalue()
