"""One pedestrian's behaviour over a track: walk/stand plan, transitions, and the full 3D motion.

A single gait amplitude a(t) in [0, 1] carries the state: the walking speed is a * v, leg angles
blend the standing posture (a = 0) with the normative gait curves (a = 1), and the gait phase is
the integral of the speed-dependent stride frequency, so steps shorten and slow together.
Transitions follow the gait literature:
- Gait termination (walk -> stand) takes about one to two steps after the stop is planned
  (Jaeger & Vanitchatchavan 1992, J. Biomech. 25:1233): a decays over 1.0-2.0 s.
- Gait initiation (stand -> walk) reaches steady-state speed by the end of the first stride,
  about 1-1.5 s (Breniere & Do 1986, J. Biomech. 19:1035): a rises over 0.8-1.6 s.
The walking label is a > 0.35 (the first visible step on initiation, the last one on stopping),
a judgement frame-level annotators also have to make.
"""

from __future__ import annotations

import numpy as np

from pedstate.synthetic import arms, gait, signals, standing
from pedstate.synthetic.skeleton import Body, forward_kinematics, leg_points, pelvis_rotation

KINDS = ("walk", "stand", "walk_stand", "stand_walk", "walk_stand_walk", "stand_walk_stand")
WALK_LABEL_THRESHOLD = 0.35


def sample_kind(u: float, p_transition: float, p_stand: float) -> str:
    """Behaviour kind from a uniform number u (the caller passes a low-discrepancy sequence so
    the dataset's class ratio and transition share vary little between seeds)."""
    if u < p_transition:
        w = np.cumsum([0.45, 0.35, 0.12, 0.08])
        return KINDS[2 + int(np.searchsorted(w, u / p_transition * w[-1]))]
    return "stand" if u < p_transition + p_stand else "walk"


def gait_amplitude(rng: np.random.Generator, T: int, fps: float, kind: str) -> np.ndarray:
    """a(t) for the planned sequence of states, with min-jerk transitions."""
    t = np.arange(T) / fps
    states = kind.split("_")
    n = len(states) - 1
    if n == 0:
        return np.full(T, 1.0 if kind == "walk" else 0.0)
    # transition onsets: walking segments are longer than standing ones within a track (in JAAD
    # about 80% of the frames of tracks with a transition are walking)
    w = np.array([rng.uniform(1.0, 3.0) if s == "walk" else rng.uniform(0.25, 1.0) for s in states])
    cuts = np.cumsum(w)[:-1] / w.sum() * T / fps
    a0 = 1.0 if states[0] == "walk" else 0.0
    deltas, durs = [], []
    level = a0
    for s in states[1:]:
        target = 1.0 if s == "walk" else 0.0
        deltas.append(target - level)
        durs.append(rng.uniform(1.0, 2.0) if target == 0 else rng.uniform(0.8, 1.6))
        level = target
    starts = cuts - 0.5 * np.array(durs)
    return np.clip(a0 + signals.steps(t, starts, deltas, durs), 0.0, 1.0)


def sample_style(rng: np.random.Generator) -> dict:
    """Per-person idiosyncrasy: gait ranges, arm swing, fidgeting, busy hands while walking."""
    return {
        "hip_gain": rng.normal(1.0, 0.08), "knee_gain": rng.normal(1.0, 0.08),
        "arm_gain": float(np.exp(rng.normal(0.0, 0.35))), "fidget": rng.uniform(0.5, 1.6),
        "busy_walker": 1.0 if rng.random() < 0.45 else 0.0,
        # foot progression angle 5-10 deg out in most adults, a few straight or toed in
        "out_toe": float(np.deg2rad(rng.normal(7.0, 4.0))), "frontal_gain": float(np.exp(rng.normal(0.0, 0.3))),
    }  # fmt: skip


def _footlock(body: Body, ch: dict, shift: np.ndarray) -> np.ndarray:
    """Per-frame pelvis displacement (T-1, 2) in the body frame that keeps the weight-bearing
    heel/toe point still on the ground: minus that point's motion relative to the pelvis. The
    walking speed then emerges from cadence x leg geometry, as in real gait, with no skating."""
    T = len(shift)
    legs = leg_points(body, ch, pelvis_rotation(ch, np.zeros(T)))
    feet = np.stack([legs[0][3], legs[0][4], legs[1][3], legs[1][4]], 1)[..., :2] + shift[:, None]
    z = np.stack([legs[0][3], legs[0][4], legs[1][3], legs[1][4]], 1)[..., 2]
    low = np.where(np.repeat(ch["contact"], 2, axis=1), z, np.inf).argmin(1)[:-1]
    rows = np.arange(T - 1)
    return -(feet[rows + 1, low] - feet[rows, low])


# Walkers' step width: "narrow", as people walk at their preferred speed (below), or "drawn" from
# the standers' range (standing.stance_width), so that the feet's spacing says nothing of the class.
STEP_WIDTHS = ("narrow", "drawn")
NARROW = STEP_WIDTHS[0]  # the default


def step_width_adduction(rng: np.random.Generator, body: Body, leg: float, out_toe: float,
                         step_width: str = NARROW) -> float:
    """The static hip angle (abduction +, radians) that puts the walking feet one step width apart.

    Walkers set each foot down near the body's midline: the step width between the heel centres
    is about 0.08-0.12 m in adults at their preferred speed (Murray, Drought & Kory 1964, "Walking
    patterns of normal men", J. Bone Joint Surg. 46-A:335: ~8 cm; Donelan, Kram & Kuo 2001, Proc.
    R. Soc. B 268:1985), much narrower than the hip keypoints (~0.19 m apart) and than a standing
    stance, so the legs are adducted through the cycle: seen head-on or from behind, the feet
    come together when walking and stand apart when standing. The out-toeing rotation of the
    thigh (``out_toe``) swings the shank of the flexed knee inwards too, by about shank x
    sin(knee) x sin(out_toe) per leg at the knee's mean flexion over the cycle (~24 deg); the
    angle allows for it. ``step_width="drawn"``: the width is drawn as a stander's stance instead
    (feet together to wide; people differ, slow walkers walk wider, estimators place ankles
    differently).
    """
    if step_width == "drawn":
        width = standing.stance_width(rng, body.height)
    else:
        width = rng.uniform(0.06, 0.14) * body.height / 1.7
    inward = body.shank * np.sin(gait.curve_mean("knee")) * np.sin(out_toe)
    return float(np.arctan2(width + 2 * inward - body.hip_width, 2 * leg))


def simulate_person(rng: np.random.Generator, T: int, fps: float, body: Body, speed: float,
                    heading: float, start_xy, kind: str, style: dict | None = None,
                    arm_activity: str | None = None, step_width: str = NARROW) -> dict:
    """3D motion of one pedestrian over T frames (``step_width``: one of ``STEP_WIDTHS``).

    Returns the forward-kinematics output (coco, extra, head_fwd, body_fwd in world metres) plus
    a (gait amplitude), label (1 walking / 0 standing), gesture (hand_gesture per frame), speed.
    """
    style = style or sample_style(rng)
    t = np.arange(T) / fps
    a = gait_amplitude(rng, T, fps, kind)
    leg = body.thigh + body.shank + body.ankle
    v = speed * a
    phase = gait.gait_phase(v, leg, fps, rng.uniform(0, 1))
    pel = gait.pelvis_and_trunk(phase, v)
    st = standing.standing_posture(rng, t, leg, style,
                                   standing.stance_abduction(rng, body.hip_width, leg, body.height))
    A = a[:, None]
    fr = gait.hip_frontal(phase, v, style["out_toe"], style["frontal_gain"])
    ch = {
        "hip_abd": (1 - A) * st["hip_abd"]
        + A * (step_width_adduction(rng, body, leg, style["out_toe"], step_width)
               + np.stack([-pel["sway_y"], pel["sway_y"]], 1) / leg)
        + fr["hip_abd"],
        "hip_rot": fr["hip_rot"],  # standing keeps the out-toeing, walking adds the swing
        "pelvis_rot": (1 - a) * st["pelvis_rot"] + pel["pelvis_rot"],
        "pelvis_obl": (1 - a) * st["pelvis_obl"] + pel["pelvis_obl"],
        "trunk_lean": (1 - a) * st["trunk_lean"] + a * pel["trunk_lean"],
        "trunk_side": (1 - a) * st["trunk_side"],
        "trunk_twist": pel["trunk_twist"] + np.deg2rad(3) * signals.lowfreq_noise(rng, t, 0.05, 0.4)[:, 0],
    }  # fmt: skip
    hs = standing.head_turns(rng, t, 40.0, rng.uniform(1.5, 5.0))
    # a stander looking around turns the trunk too, by a third of the head's turn or so
    ch["trunk_twist"] = ch["trunk_twist"] + (1 - a) * rng.uniform(0.2, 0.5) * hs["head_yaw"]
    hw = standing.head_turns(rng, t, 15.0, rng.uniform(2.0, 8.0))
    ar = arms.arm_activities(rng, t, fps, a < 0.5, style["busy_walker"], arm_activity)
    ch["head_yaw"] = (1 - a) * hs["head_yaw"] + a * hw["head_yaw"]
    ch["head_pitch"] = (1 - a) * hs["head_pitch"] + a * hw["head_pitch"] + ar["head_pitch"]
    sw = gait.arm_swing(phase, v, style["arm_gain"])
    ch["sh_flex"] = ar["sh_flex"] + ar["swing_gain"] * sw["sh_flex"]
    ch["elbow"] = np.clip(ar["elbow"] + ar["swing_gain"] * sw["elbow"], 0.0, np.deg2rad(150))
    ch["sh_abd"], ch["sh_rot"] = ar["sh_abd"], ar["sh_rot"]
    # heading: slow drift while walking; standers face their own way and turn in place
    drift = np.deg2rad(rng.uniform(0, 6)) * signals.lowfreq_noise(rng, t, 0.02, 0.15)[:, 0]
    offset = rng.normal(0, np.deg2rad(35)) if kind != "walk" else 0.0
    ch["heading"] = heading + drift + (1 - a) * (offset + st["heading_delta"])
    # progression: the foot on the ground does not slide (see _footlock); the hip range is
    # rescaled until the resulting steady speed matches the person's walking speed
    shift = (1 - A) * st["shift"] + A * np.stack([0 * a, pel["sway_y"]], 1)
    stance = np.stack([((phase + 0.5) % 1.0) < 0.62, (phase % 1.0) < 0.62], 1)
    ch["contact"] = stance | (a < 0.3)[:, None]
    steady = a[:-1] > 0.9
    gain = style["hip_gain"]
    for _ in range(3):  # usually converges in two passes
        walk = gait.leg_angles(phase, speed, leg, dict(style, hip_gain=gain))
        for name, w in (("hip_flex", "hip"), ("knee", "knee"), ("ankle", "ankle")):
            ch[name] = (1 - A) * st[name] + A * walk[w]
        d = _footlock(body, ch, shift)
        if steady.sum() < fps:
            break
        ratio = speed / max(d[steady, 0].mean() * fps, 1e-3)
        if abs(ratio - 1) < 0.03:
            break
        gain *= float(np.clip(ratio, 0.7, 1.4))
    psi = ch["heading"][:-1]
    c, s = np.cos(psi), np.sin(psi)
    d_w = np.stack([c * d[:, 0] - s * d[:, 1], s * d[:, 0] + c * d[:, 1]], 1)
    travel = np.concatenate([np.zeros((1, 2)), np.cumsum(d_w, 0)])
    c, s = np.cos(ch["heading"]), np.sin(ch["heading"])
    shift_w = np.stack([c * shift[:, 0] - s * shift[:, 1], s * shift[:, 0] + c * shift[:, 1]], 1)
    ch["root"] = np.asarray(start_xy, float)[None] + travel + shift_w
    out = forward_kinematics(body, ch)
    out.update(a=a, label=(a > WALK_LABEL_THRESHOLD).astype(np.int8), gesture=ar["gesture"],
               speed=np.r_[np.linalg.norm(d_w, axis=1), 0.0] * fps, heading=ch["heading"])
    return out
