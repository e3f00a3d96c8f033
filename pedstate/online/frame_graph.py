"""The whole per-frame step as one torch module, exported as one ONNX graph: keypoints, boxes and
each track's carried state in, p_walking and the new state out. Nothing is computed outside it.

Inputs (N tracks, N dynamic; only those the groups read are graph inputs):
  keypoints  (N, 17, 3) float32  COCO-17 x, y, confidence (finite; a missing joint has confidence 0)
  boxes      (N, 4) float32      xyxy (the box group)
  ego        (N,) int64          ego-vehicle state codes, -1 unknown (the box group)
  state      (N, S) float32      the recurrent state (``step.StepModule``'s layout)
  history    (N, K) float64      the feature history (``history_layout``)
Outputs: p_walking (N,), state_out (N, S), history_out (N, K).

A track's first frame starts from all-zero state and history rows; after each frame the caller
keeps the two ``*_out`` rows for the track's next frame (a frame where the track is absent passes
nothing and changes nothing). So every track's carried state is two plain arrays and the "is this
a new track" flag is the zero row itself: every validity flag and frame counter in the history is
0 there. Features are computed as ``features.pose`` (float32), ``features.scale`` and
``features.box`` (float64) compute them; the parity tests hold the graph to ``OnlineEstimator``.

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

from pedstate.features import FeatureConfig, box, pose, scale
from pedstate.features.groups import group_dims
from pedstate.online.step import fold_weights, state_size
from pedstate.tracks.keypoints import J, NUM_JOINTS

PI = math.pi
POSE_PARTS = ("distance_prev", "distance_prev_ok", "angle_prev", "angle_prev_ok")  # float32 values, first in the row
L_SCALE = max(scale.LAGS) + 1  # forward-filled log lengths kept: this frame and the 30 before


def history_layout(cfg: FeatureConfig, groups: list[str]) -> list[tuple[str, int, int]]:
    """(name, start, end) of each part of a track's history row, for the groups in use.

    >>> history_layout(FeatureConfig(groups=["angle_dynamic"]), ["angle_dynamic"])
    [('angle_prev', 0, 16), ('angle_prev_ok', 16, 32)]
    """
    parts = []
    if cfg.dynamic and "distance" in groups:
        parts += [("distance_prev", 12), ("distance_prev_ok", 12)]
    if "angle_dynamic" in groups:
        parts += [("angle_prev", 16), ("angle_prev_ok", 16)]
    if "scale" in groups:
        parts += [("scale_seen", 1), ("scale_log_length", L_SCALE), ("scale_ok", L_SCALE)]
    if "box" in groups:
        parts += [("box_seen", 1), ("box_previous", 5), ("box_signals", box.HIST * box.NUM_SIGNALS),
                  ("box_band_energy", box.ENERGY * 5 * len(box.BANDS))]
    out, start = [], 0
    for name, size in parts:
        out.append((name, start, start + size))
        start += size
    return out


def wrap(a: torch.Tensor) -> torch.Tensor:
    """``pose.wrap`` for differences of two angles (|a| < 3 pi)."""
    r = a + PI
    r = torch.where(r >= 2 * PI, r - 2 * PI, r)
    r = torch.where(r < 0, r + 2 * PI, r)
    return r - PI


class FoldedStep(nn.Module):
    """The network's eval-mode step on ``step.fold_weights``' weights, written out as matmuls and
    elementwise ops: a few large kernels (ONNX Runtime's GRU/LSTM ops are slow on many rows of
    one step), the layout of ``step.StepModule`` (same state, same p_walking to float rounding).

    Example:
        >>> from pedstate.model import MotionStateNet
        >>> from pedstate.online.step import StepModule
        >>> net = MotionStateNet({"position": 20, "box": 5}, rnn="lstm").eval()
        >>> x, s = torch.randn(3, 25), torch.randn(3, 128)
        >>> a, b = FoldedStep(net)(x, s), StepModule(net)(x, s)
        >>> bool(torch.allclose(a[0], b[0], atol=1e-6) and torch.allclose(a[1], b[1], atol=1e-6))
        True
    """

    def __init__(self, net):
        super().__init__()
        w = {k: torch.from_numpy(v) for k, v in fold_weights(net).items()}
        self.dims = list(net.config.group_dims.values())
        self.layers, self.hidden = net.config.num_layers, net.config.hidden_size
        self.lstm = net.config.rnn == "lstm"
        H = self.hidden
        for l in range(self.layers):
            if not self.lstm:  # two products: the fused GRU matrix's two zero blocks are a quarter of its FLOPs
                fused = w.pop(f"rnn_w{l}")
                E = fused.shape[0] - H
                w[f"rnn_wi{l}"] = fused[:E, :3 * H].contiguous()  # r, z, n of the input
                w[f"rnn_wh{l}"] = torch.cat([fused[E:, :2 * H], fused[E:, 3 * H:]], dim=1).contiguous()  # r, z, n
        for k, v in w.items():
            self.register_buffer(k, v)

    def forward(self, x: torch.Tensor, state: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        H, L = self.hidden, self.layers
        inp = torch.tanh(x @ self.emb_w + self.emb_b)
        hs, cs = [], []
        for l in range(L):
            h = state[:, l * H:(l + 1) * H]
            b = getattr(self, f"rnn_b{l}")
            if not self.lstm:
                gi, gh = inp @ getattr(self, f"rnn_wi{l}"), h @ getattr(self, f"rnn_wh{l}")
                rz = torch.sigmoid(gi[:, :2 * H] + gh[:, :2 * H] + b[:2 * H])
                n = torch.tanh(gi[:, 2 * H:] + b[2 * H:3 * H] + rz[:, :H] * (gh[:, 2 * H:] + b[3 * H:]))
                h = n + rz[:, H:] * (h - n)
                hs.append(h)
                inp = h
                continue
            g = torch.cat([inp, h], dim=1) @ getattr(self, f"rnn_w{l}") + b
            if self.lstm:
                c = state[:, (L + l) * H:(L + l + 1) * H]
                gates = torch.sigmoid(g)
                c = gates[:, H:2 * H] * c + gates[:, :H] * torch.tanh(g[:, 2 * H:3 * H])
                h = gates[:, 3 * H:] * torch.tanh(c)
                cs.append(c)
            hs.append(h)
            inp = h
        logit = inp @ self.head_w + self.head_b  # the folded head is divided by the temperature already
        return torch.sigmoid(logit), torch.cat(hs + cs, dim=1)


# The pose groups from one matmul: every coordinate difference they use is linear in the keypoints.
# Columns of LINEAR (51 keypoint values -> these), in blocks:
POS = [(j, c) for j in pose.LIMB_JOINTS for c in (0, 1)]  # limb joint - neck, x0 y0 x1 y1 ...


def _linear_map() -> tuple[torch.Tensor, dict[str, slice]]:
    """(51, M) float32: keypoints (N, 51) @ it = the blocks named in the dict (N, block width)."""
    cols, blocks = [], {}
    ls, rs = J["l_shoulder"], J["r_shoulder"]

    def block(name, entries):
        blocks[name] = slice(len(cols), len(cols) + len(entries))
        cols.extend(entries)

    neck = lambda c: {(ls, c): -0.5, (rs, c): -0.5}  # noqa: E731
    diff = lambda a, b, c, sign=1.0: {(a, c): sign, (b, c): -sign}  # noqa: E731
    block("position", [{(j, c): 1.0, **neck(c)} for j, c in POS])
    block("pair_dxdy", [diff(a, b, c) for c in (0, 1) for a, b in pose.PAIRS])
    block("norm_x", [diff(a, b, 0) for a, b in pose.PAIRS] + [diff(J["l_hip"], J["r_hip"], 0)])
    block("norm_y", [diff(a, b, 1) for a, b in pose.PAIRS] + [diff(J["l_hip"], J["r_hip"], 1)])
    block("dir_x", [diff(b, a, 0) for a, b in pose.SEGMENTS + pose.CROSS])  # x_b - x_a
    block("dir_y", [diff(a, b, 1) for a, b in pose.SEGMENTS + pose.CROSS])  # -(y_b - y_a): image y points down
    block("y", [{(j, 1): 1.0} for j in range(NUM_JOINTS)])
    block("conf", [{(j, 2): 1.0} for j in range(NUM_JOINTS)])  # exact: 1 x c plus zeros (no Gather pass)
    A = torch.zeros(NUM_JOINTS * 3, len(cols))
    for k, entry in enumerate(cols):
        for (j, c), w in entry.items():
            A[3 * j + c, k] += w
    return A, blocks


def _validity_map() -> tuple[torch.Tensor, torch.Tensor, dict[str, slice]]:
    """(17, M) 0/1 and (M,) counts: valid joints (N, 17) @ it >= counts = each column's "all its joints valid"."""
    sets, blocks = [], {}
    ls, rs = J["l_shoulder"], J["r_shoulder"]

    def block(name, entries):
        blocks[name] = slice(len(sets), len(sets) + len(entries))
        sets.extend(entries)

    block("position", [(j, ls, rs) for j, _ in POS])
    block("distance", [(a, b) for _ in range(3) for a, b in pose.PAIRS])
    seg = [(a, b) for a, b in pose.SEGMENTS]
    ang = seg + [seg[k] + seg[k + 4] for k in range(4)] + [(a, b) for a, b in pose.CROSS]  # the 16 raw angles
    block("angle", ang)
    block("angle2", ang + ang)  # sin and cos
    block("hips", [(J["l_hip"], J["r_hip"])])
    block("height", [tuple(range(NUM_JOINTS))])  # >= 2 valid joints (count below)
    B = torch.zeros(NUM_JOINTS, len(sets))
    need = torch.zeros(len(sets))
    for k, joints in enumerate(sets):
        B[list(joints), k] = 1.0
        need[k] = len(joints)
    need[blocks["height"]] = 2.0
    return B, need, blocks


class FrameStep(nn.Module):
    """One frame of N tracks: features of the groups in ``net``'s order, then the network's step."""

    def __init__(self, net, cfg: FeatureConfig, groups: list[str] | None = None):
        super().__init__()
        self.step = FoldedStep(net)
        self.cfg = cfg
        self.groups = list(groups or net.config.group_dims)
        A, self.lin = _linear_map()
        B, need, self.val = _validity_map()
        self.register_buffer("A", A)
        self.register_buffer("B", B)
        self.register_buffer("need", need)
        dims = group_dims(cfg)
        if [dims[g] for g in self.groups] != self.step.dims:
            raise ValueError(f"the network's inputs {self.step.dims} are not the groups {self.groups} of {cfg}")
        self.layout = history_layout(cfg, self.groups)
        self.slices = {name: (a, b) for name, a, b in self.layout}
        self.history_size = self.layout[-1][2] if self.layout else 0
        self.state_size = state_size(net.hparams())
        self.thr = float(cfg.conf_threshold)
        self.eval()

    @property
    def inputs(self) -> list[str]:
        """The graph's input names, in order."""
        pose_in = any(g != "box" for g in self.groups)
        return [*(["keypoints"] if pose_in else []), *(["boxes", "ego", "image_width"] if "box" in self.groups else []),
                "state", *(["history"] if self.history_size else [])]

    def _h(self, history, name):
        a, b = self.slices[name]
        return history[:, a:b]

    def forward(self, keypoints, boxes, ego, state, history, image_width=None):
        feats, new_hist = {}, {}
        pose_parts = [name for name, _, _ in self.layout if name in POSE_PARTS]
        # the pose groups' history is float32 data: one cast in, one out (not one per part)
        hist32 = history[:, :self.slices[pose_parts[-1]][1]].to(torch.float32) if pose_parts else None
        if any(g != "box" for g in self.groups):
            self._pose(keypoints, hist32, history, feats, new_hist)
        if "box" in self.groups:
            self._box(boxes, ego, history, image_width, feats, new_hist)
        x = torch.cat([feats[g] for g in self.groups], dim=1)
        p, state_out = self.step(x, state)
        parts = [torch.cat([new_hist[n] for n in pose_parts], dim=1).double()] if pose_parts else []
        parts += [new_hist[name] for name, _, _ in self.layout if name not in POSE_PARTS]
        hist_out = torch.cat(parts, dim=1) if parts else history
        return p, state_out, hist_out

    def _pose(self, kp, hist32, history, feats, new_hist):
        n = kp.shape[0]
        L = kp.reshape(n, NUM_JOINTS * 3) @ self.A
        blk = lambda name: L[:, self.lin[name]]  # noqa: E731
        vb = blk("conf") >= self.thr
        if any(g in self.groups for g in ("position", "distance", "angle", "angle_dynamic")):
            ok = (vb.to(torch.float32) @ self.B >= self.need).to(torch.float32)
            val = lambda name: ok[:, self.val[name]]  # noqa: E731
            y = blk("y")
            inf = torch.tensor(float("inf"))
            top = torch.where(vb, y, inf).amin(dim=1, keepdim=True)
            bottom = torch.where(vb, y, -inf).amax(dim=1, keepdim=True)
            h = torch.where(val("height") > 0, bottom - top, 0.0)  # < 2 valid joints: 0
            H = torch.clamp(h, min=pose.MIN_HEIGHT)
        if "position" in self.groups:
            feats["position"] = blk("position") / H * val("position")
        if "distance" in self.groups:
            nx, ny = blk("norm_x"), blk("norm_y")
            norms = torch.sqrt(nx * nx + ny * ny)  # the 4 pairs, then the hips
            hip_w = torch.maximum(norms[:, 4:] * val("hips"), pose.HIP_FLOOR * H)
            d = torch.cat([norms[:, :4] / hip_w, blk("pair_dxdy") / H], dim=1) * val("distance")
            if self.cfg.dynamic:
                prev, prev_ok = self._h(hist32, "distance_prev"), self._h(hist32, "distance_prev_ok")
                diff = (d - prev) * (val("distance") * prev_ok)
                new_hist["distance_prev"], new_hist["distance_prev_ok"] = d, val("distance")
                d = torch.cat([d, diff], dim=1)
            feats["distance"] = d
        if "angle" in self.groups or "angle_dynamic" in self.groups:
            s = torch.atan2(blk("dir_y"), blk("dir_x"))  # 8 segments, then the 4 cross-limb pairs
            ang = torch.cat([s[:, :8], wrap(s[:, :4] - s[:, 4:8]), s[:, 8:]], dim=1) * val("angle")
            if "angle" in self.groups:
                feats["angle"] = torch.cat([torch.sin(ang), torch.cos(ang)], dim=1) * val("angle2")
            if "angle_dynamic" in self.groups:
                prev, prev_ok = self._h(hist32, "angle_prev"), self._h(hist32, "angle_prev_ok")
                feats["angle_dynamic"] = wrap(ang - prev) * (val("angle") * prev_ok)
                new_hist["angle_prev"], new_hist["angle_prev_ok"] = ang, val("angle")
        if "scale" in self.groups:
            self._scale(kp, vb, history, feats, new_hist)

    def _scale(self, kp, vb, history, feats, new_hist):
        k = kp.double()
        ls, rs, la, ra = scale.SHOULDERS + scale.ANKLES
        neck = 0.5 * (k[:, ls, :2] + k[:, rs, :2])
        left_lower = vb[:, la] & (~vb[:, ra] | (k[:, la, 1] >= k[:, ra, 1]))  # argmax: the left one on ties
        lower = torch.where(left_lower[:, None], k[:, la, :2], k[:, ra, :2])
        d = lower - neck
        length = torch.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])
        ok = vb[:, ls] & vb[:, rs] & (vb[:, la] | vb[:, ra]) & (length >= 1.0)
        lt = torch.log(torch.clamp(length, min=1.0))
        seen = self._h(history, "scale_seen")
        vals, oks = self._h(history, "scale_log_length"), self._h(history, "scale_ok")
        now_ok = ok[:, None] | (oks[:, :1] > 0)
        now = torch.where(ok[:, None], lt[:, None], vals[:, :1])  # carried forward where not seen
        vals = torch.cat([now, vals[:, :-1]], dim=1)  # index k: k frames back
        oks = torch.cat([now_ok.double(), oks[:, :-1]], dim=1)
        out = []
        for lag in scale.LAGS:
            span = torch.clamp(seen, max=float(lag))
            back = torch.gather(vals, 1, span.long())
            back_ok = torch.gather(oks, 1, span.long()) > 0
            r = torch.clamp((now - back) / torch.clamp(span, min=1.0) * scale.FPS, -scale.LIMIT, scale.LIMIT)
            out.append(torch.where(now_ok & back_ok, r, 0.0))
        feats["scale"] = torch.cat(out, dim=1).to(torch.float32)
        new_hist["scale_seen"], new_hist["scale_log_length"], new_hist["scale_ok"] = seen + 1, vals, oks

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
