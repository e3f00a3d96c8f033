"""The paper's four pose groups computed the obvious way: a Python loop over frames and joints.

The straightforward definition that the vectorised ``extract`` is checked against (the tests) and
timed against (``python -m pedstate.bench --only features``); nothing else runs it.

Example:
    >>> import numpy as np
    >>> from pedstate.features import FeatureConfig, extract
    >>> from pedstate.synthetic.workload import gait_tracks
    >>> track, cfg = gait_tracks(300, seed=0)[0], FeatureConfig()
    >>> ref, fast = per_frame_extract(track, cfg), extract(track, cfg)
    >>> all(np.allclose(ref[g], fast[g], atol=2e-4) for g in cfg.groups)
    True
"""

from __future__ import annotations

import math

import numpy as np

from pedstate.features.groups import FeatureConfig
from pedstate.features.pose import CROSS, HIP_FLOOR, LIMB_JOINTS, MIN_HEIGHT, PAIRS, SEGMENTS
from pedstate.tracks.keypoints import J
from pedstate.tracks.track import Track


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def _frame(kp: np.ndarray, ok: list[bool]) -> tuple[list, list, list, list, list]:
    """One frame's position, distance, raw angles and validities, joint by joint."""
    ys = [kp[j][1] for j in range(len(kp)) if ok[j]]
    H = max(max(ys) - min(ys), MIN_HEIGHT) if len(ys) >= 2 else MIN_HEIGHT
    ls, rs = J["l_shoulder"], J["r_shoulder"]
    nx, ny, neck_ok = (kp[ls][0] + kp[rs][0]) / 2, (kp[ls][1] + kp[rs][1]) / 2, ok[ls] and ok[rs]
    pos = []
    for j in LIMB_JOINTS:
        keep = ok[j] and neck_ok
        pos += [(kp[j][0] - nx) / H if keep else 0.0, (kp[j][1] - ny) / H if keep else 0.0]
    lh, rh = J["l_hip"], J["r_hip"]
    hip = math.hypot(kp[lh][0] - kp[rh][0], kp[lh][1] - kp[rh][1]) if ok[lh] and ok[rh] else 0.0
    hip = max(hip, HIP_FLOOR * H)
    norms, dxs, dys, d_ok = [], [], [], []
    for a, b in PAIRS:
        both = ok[a] and ok[b]
        dx, dy = kp[a][0] - kp[b][0], kp[a][1] - kp[b][1]
        norms.append(math.hypot(dx, dy) / hip if both else 0.0)
        dxs.append(dx / H if both else 0.0)
        dys.append(dy / H if both else 0.0)
        d_ok.append(both)
    seg = [math.atan2(-(kp[b][1] - kp[a][1]), kp[b][0] - kp[a][0]) for a, b in SEGMENTS + CROSS]
    seg_ok = [ok[a] and ok[b] for a, b in SEGMENTS + CROSS]
    ang = seg[:8] + [_wrap(seg[i] - seg[i + 4]) for i in range(4)] + seg[8:]
    a_ok = seg_ok[:8] + [seg_ok[i] and seg_ok[i + 4] for i in range(4)] + seg_ok[8:]
    ang = [a if k else 0.0 for a, k in zip(ang, a_ok)]
    return pos, norms + dxs + dys, d_ok * 3, ang, a_ok


def per_frame_extract(track: Track, cfg: FeatureConfig) -> dict[str, np.ndarray]:
    """The pose groups computed the obvious way: a Python loop over frames and joints."""
    rows = {g: [] for g in ("position", "distance", "angle", "angle_dynamic")}
    prev = None
    for t in range(len(track)):
        kp = track.keypoints[t].tolist()
        ok = [bool(track.pose_mask[t]) and c >= cfg.conf_threshold for _, _, c in kp]
        pos, dist, d_ok, ang, a_ok = _frame(kp, ok)
        rows["position"].append(pos)
        rows["angle"].append([math.sin(a) * k for a, k in zip(ang, a_ok)] +
                             [math.cos(a) * k for a, k in zip(ang, a_ok)])
        if prev is None:
            dd, da = [0.0] * 12, [0.0] * 16
        else:
            pd, pdok, pa, paok = prev
            dd = [x - y if k and pk else 0.0 for x, y, k, pk in zip(dist, pd, d_ok, pdok)]
            da = [_wrap(x - y) if k and pk else 0.0 for x, y, k, pk in zip(ang, pa, a_ok, paok)]
        rows["distance"].append(dist + dd if cfg.dynamic else dist)
        rows["angle_dynamic"].append(da)
        prev = dist, d_ok, ang, a_ok
    return {g: np.array(rows[g], np.float32).reshape(len(track), -1) for g in cfg.groups}
