"""Library pedestrians: real recorded motion (``pedstate.motion``) put on a drawn body, for the scene.

What a library pedestrian keeps from its recording is the motion alone:
- **Body redrawn.** Each bone keeps its direction frame by frame and takes the length of the
  generator's drawn ``Body``: hip and shoulder spacing, torso, neck, limbs, face, foot (heel and
  toe points placed about the ankle as the generator's figure places them, pitched with the
  recorded foot). The pelvis path scales with the leg length (a longer leg takes longer steps);
  every frame the lowest heel or toe point touches the floor, as in the generator's kinematics.
  So proportions carry no trace of the source rig and follow the same distribution in both classes.
- **Stance drawn.** Both legs turn about their hip joints (about the body's forward axis) so that
  the mean ankle spacing is drawn for standers (``STANCE``, 0.45-1.5 x the hip spacing: feet
  together to wide, as people stand) and, for walkers, is the recording's own step width scaled
  with the leg, not the sum of a drawn hip width and the source's leg directions (with
  ``step_width="drawn"``, drawn as a stander's).
- **Mirrored** left for right half of the time, played at 0.92-1.08 of the recorded tempo
  (``TEMPO``), walkers down to 0.72 (``SLOWEST``: a stroll's cadence, ~80 steps a minute from a
  recorded walk's ~110; the library's walkers walk at their comfortable speeds, and many in the
  street walk slower), turned to the scene's heading (walkers walk along it; standers face it +- 35 deg,
  as the procedural standers).
Segments come from runs of one label (``Library.runs``): unlabelled frames (between the standing
and walking speeds, steps about, bending, glitches) are never filmed, so every frame has a label.
Within a class each source (rig) is drawn equally often, its runs in proportion to their length.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from pedstate.motion.labels import WALKING
from pedstate.motion.library import Library
from pedstate.synthetic.behaviour import NARROW
from pedstate.synthetic.skeleton import Body, contact_height

MIRROR = np.array([0, 2, 1, 4, 3, 6, 5, 8, 7, 10, 9, 12, 11, 14, 13, 16, 15, 18, 17])
MIN_FRAMES = 15  # the shortest track the scene keeps
TEMPO = 0.08  # recordings play at 0.92-1.08 of their speed: cadence and speed vary as between walks
SLOWEST = 0.72  # walkers may play slower still, down to this: strolling
STANCE = (0.45, 1.5)  # a drawn mean ankle spacing, over the hip spacing: feet together to wide


def retime(points: np.ndarray, t: np.ndarray) -> np.ndarray:
    """points (T,K,3) at the fractional frame positions t (linear between frames).

    >>> retime(np.arange(4.0).reshape(4, 1, 1), np.array([0.5, 2.25]))[:, 0, 0].tolist()
    [0.5, 2.25]
    """
    i = np.clip(np.floor(t).astype(int), 0, len(points) - 2)
    w = (t - i)[:, None, None]
    return points[i] * (1 - w) + points[i + 1] * w


@lru_cache(maxsize=4)
def library(directory: str | None) -> Library:
    """The library at ``directory`` (None: the shipped one), read once per process."""
    return Library(directory)


def _unit(v):
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-9)


def _rotate(v, axis, angle):
    """Rodrigues: v (T,3) about unit axis (T,3) by angle (scalar or (T,))."""
    angle = np.broadcast_to(angle, v.shape[:1])[:, None]
    c, s = np.cos(angle), np.sin(angle)
    return v * c + np.cross(axis, v) * s + axis * (axis * v).sum(-1, keepdims=True) * (1 - c)


def facing(points: np.ndarray) -> np.ndarray:
    """(T,3) horizontal unit normal of the hip and shoulder lines (the way the body faces)."""
    side = points[:, 11] - points[:, 12] + points[:, 5] - points[:, 6]
    return _unit(np.stack([side[:, 1], -side[:, 0], 0 * side[:, 0]], 1))


def choose_run(rng: np.random.Generator, lib: Library, walking: bool, min_frames: int = MIN_FRAMES):
    """(recording, start, stop) of a labelled run of the class: a source (rig) uniformly among
    those with such runs, then a run by its length."""
    want = WALKING if walking else 1 - WALKING
    runs = [r for r in lib.runs if r[3] == want and r[2] - r[1] >= min_frames]
    if not runs:
        return None
    sources = sorted({lib.meta[r[0]]["map"] for r in runs})
    src = sources[int(rng.integers(len(sources)))]
    runs = [r for r in runs if lib.meta[r[0]]["map"] == src]
    w = np.array([r[2] - r[1] for r in runs], float)
    r = runs[int(rng.choice(len(runs), p=w / w.sum()))]
    return r[0], r[1], r[2]


def set_stance(pts: np.ndarray, target: float) -> np.ndarray:
    """Turn each leg (knee, ankle) about its hip so the mean lateral ankle spacing is ``target``."""
    f = facing(pts)
    lat = _unit(pts[:, 11] - pts[:, 12])
    now = ((pts[:, 15] - pts[:, 16]) * lat).sum(1).mean()
    drop = (pts[:, 11:13, 2] - pts[:, 15:17, 2]).mean()
    theta = np.arctan2(0.5 * (target - now), max(drop, 0.3))
    out = pts.copy()
    for hip, joints, sign in ((11, (13, 15), 1.0), (12, (14, 16), -1.0)):
        for j in joints:
            out[:, j] = pts[:, hip] + _rotate(pts[:, j] - pts[:, hip], f, sign * theta)
    return out


def leg_scale(src: np.ndarray, body: Body) -> float:
    """The drawn leg (hip to ankle) over the recorded one (median over frames and both legs)."""
    leg = np.linalg.norm(src[:, 13:15] - src[:, 11:13], axis=-1) + np.linalg.norm(src[:, 15:17] - src[:, 13:15], axis=-1)
    return (body.thigh + body.shank) / float(np.median(leg))


def redraw(src: np.ndarray, body: Body) -> tuple[np.ndarray, np.ndarray]:
    """Recorded points (T,19,3) -> the drawn body's COCO-17 (T,17,3) and the head's centre at eye
    level (T,3); see the module."""
    H = body.height
    out = np.zeros_like(src)
    bone = lambda a, b: _unit(src[:, b] - src[:, a])  # noqa: E731
    pelvis = src[:, 11:13].mean(1) * leg_scale(src, body)
    out[:, 11] = pelvis + 0.5 * body.hip_width * bone(12, 11)
    out[:, 12] = pelvis - 0.5 * body.hip_width * bone(12, 11)
    sh_src = src[:, 5:7].mean(1)
    neck = pelvis + (body.torso - 0.01 * H) * _unit(sh_src - src[:, 11:13].mean(1))
    out[:, 5] = neck + 0.5 * body.shoulder_width * bone(6, 5)
    out[:, 6] = neck - 0.5 * body.shoulder_width * bone(6, 5)
    for a, b, length in ((5, 7, body.upper_arm), (6, 8, body.upper_arm), (7, 9, body.forearm),
                         (8, 10, body.forearm), (11, 13, body.thigh), (12, 14, body.thigh),
                         (13, 15, body.shank), (14, 16, body.shank)):
        out[:, b] = out[:, a] + length * bone(a, b)
    eye_src = src[:, 1:3].mean(1)
    eye = neck + (body.neck + 0.01 * H) * _unit(eye_src - sh_src)
    out[:, :5] = eye[:, None] + body.face * (src[:, :5] - eye_src[:, None])
    return out[:, :17], eye


def feet(src: np.ndarray, pts: np.ndarray, body: Body) -> np.ndarray:
    """(T,4,3) l_heel, l_toe, r_heel, r_toe about the drawn ankles, pitched as the recorded foot.

    The sole's axis is the recorded ankle->toe direction pitched up by that direction's pitch when
    the foot is flat (its median in the frames where that ankle is lowest); heel and toe lie
    body.ankle below the ankle, 0.22 and 0.78 of the foot behind and ahead, as in the figure."""
    out = []
    for ank, toe in ((15, 17), (16, 18)):
        d = _unit(src[:, toe] - src[:, ank])
        pitch = np.arcsin(np.clip(-d[:, 2], -1, 1))
        low = src[:, ank, 2] <= np.percentile(src[:, ank, 2], 20) + 0.01
        flat = np.median(pitch[low])
        side = _unit(np.cross(d, np.array([0.0, 0.0, 1.0])))  # the foot's pitch axis
        a = _rotate(d, side, flat)  # the sole's axis, level when the recorded foot is flat
        n = _unit(np.cross(side, a))  # the foot's up
        n = np.where((n[:, 2] < 0)[:, None], -n, n)
        base = pts[:, ank] - body.ankle * n
        out += [base - 0.22 * body.foot * a, base + 0.78 * body.foot * a]
    return np.stack(out, 1)


def simulate_library_person(rng: np.random.Generator, L: int, fps: float, body: Body, heading: float,
                            walking: bool, directory: str | None = None, step_width: str = NARROW) -> dict | None:
    """A library pedestrian of about L frames (fewer where its run is shorter), in the shape of
    ``behaviour.simulate_person``'s output (``step_width`` as there); None when the library has
    no run of the class."""
    if abs(fps - 30.0) > 1e-6:
        raise ValueError(f"the motion library is at 30 fps; synthetic fps is {fps}")
    lib = library(directory)
    pick = choose_run(rng, lib, walking)
    if pick is None:
        return None
    r, a, b = pick
    rate = rng.uniform(SLOWEST if walking else 1 - TEMPO, 1 + TEMPO)  # played faster or slower
    T = min(L, int((b - a - 1) / rate) + 1)
    span = (T - 1) * rate
    t = rng.uniform(a, b - 1 - span) + rate * np.arange(T) if b - 1 - span > a else a + rate * np.arange(T)
    src = retime(lib.recording(r).points.astype(np.float64), np.minimum(t, b - 1))
    if rng.random() < 0.5:  # mirrored: left for right
        src = src[:, MIRROR] * np.array([1.0, -1.0, 1.0])
    pts, eye = redraw(src, body)
    if walking and step_width == NARROW:
        recorded = ((src[:, 15] - src[:, 16]) * _unit(src[:, 11] - src[:, 12])).sum(1).mean()
        target = recorded * leg_scale(src, body)
    else:
        target = rng.uniform(*STANCE) * body.hip_width
    pts = set_stance(pts, target)
    foot = feet(src, pts, body)
    # turn to the scene's heading: walkers' mean travel, standers' mean facing (+- 35 deg)
    pelvis = pts[:, 11:13].mean(1)
    if walking:
        d = pelvis[-1, :2] - pelvis[0, :2]
        now = np.arctan2(d[1], d[0])
    else:
        f = facing(pts).mean(0)
        now = np.arctan2(f[1], f[0])
        heading = heading + rng.normal(0, np.deg2rad(35))
    c, s = np.cos(heading - now), np.sin(heading - now)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    centre = np.r_[pelvis[T // 2, :2], 0.0]
    turn = lambda x: (x - centre) @ R.T  # noqa: E731
    pts, foot, eye = turn(pts), turn(foot), turn(eye)
    up = _unit(eye - (pts[:, 5] + pts[:, 6]) / 2)
    extra = np.concatenate([(eye + 0.5 * body.head * up)[:, None], foot, pts[:, 9:10]
                            + 0.6 * body.hand * _unit(pts[:, 9:10] - pts[:, 7:8]),
                            pts[:, 10:11] + 0.6 * body.hand * _unit(pts[:, 10:11] - pts[:, 8:9])], 1)
    lift = -contact_height(extra)
    coco = pts.copy()
    coco[..., 2] += lift[:, None]
    extra[..., 2] += lift[:, None]
    head_fwd = _unit(coco[:, 0] - coco[:, 3:5].mean(1))
    body_fwd = facing(pts)
    label = np.full(T, 1 if walking else 0, np.int8)
    speed = np.r_[np.linalg.norm(np.diff(pts[:, 11:13].mean(1)[:, :2], axis=0), axis=1) * fps, 0.0]
    return {"coco": coco, "extra": extra, "head_fwd": head_fwd, "body_fwd": body_fwd, "a": label.astype(float),
            "label": label, "gesture": np.full(T, "__undefined__", dtype=object), "speed": speed,
            "heading": np.full(T, heading), "source": lib.meta[r]["name"]}
