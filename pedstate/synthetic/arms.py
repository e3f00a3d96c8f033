"""Arm and upper-body activities: why moving arms must not mean walking.

Standing pedestrians are often busy with their arms: JAAD annotates hand gestures to the driver
(greet, yield, right-of-way, other), and street footage shows people on the phone, handling bags,
talking with their hands, reaching, or idly swinging their arms. Walkers, conversely, often do
not swing their arms: a phone held to the ear or a carried bag suppresses the swing on that side
(carrying a load reduces arm swing: e.g. Meyns, Bruijn & Duysens 2013, Gait & Posture 38:555).
Each activity is a posture of the shoulder (flexion, abduction, internal rotation) and elbow
(flexion), with ranges of motion well inside normal limits (AAOS 1965: shoulder flexion 0-180,
abduction 0-180, elbow 0-150 deg), plus its own movement (a 1.5-3 Hz wave, a 0.5-2 Hz talking
gesticulation, reach bumps, a ~1 Hz idle swing like a pendulum) and a gain on gait arm swing.
Activities last a few seconds and blend with min-jerk transitions.
"""

from __future__ import annotations

import numpy as np

from pedstate.synthetic import signals

D = np.deg2rad
# base ranges (deg) of the busy arm: flex, abd, internal rotation, elbow
#   osc: (channel, amplitude range deg, frequency range Hz, kind); swing: gait swing gain
SPEC = {
    "rest":        dict(base=((-4, 6), (4, 10), (0, 20), (8, 25)), both=True, swing=1.0),
    "pockets":     dict(base=((-8, 2), (10, 20), (10, 35), (35, 60)), both=True, swing=0.15),
    "crossed":     dict(base=((15, 30), (8, 18), (60, 80), (100, 120)), both=True, swing=0.0),
    "phone_ear":   dict(base=((30, 45), (25, 45), (20, 40), (130, 148)), swing=0.0),
    "phone_look":  dict(base=((22, 40), (4, 15), (25, 45), (80, 105)), swing=0.0, head=-30,
                        osc=(3, (2, 6), (0.3, 1.0), "noise")),
    "bag":         dict(base=((-2, 6), (6, 14), (0, 15), (4, 15)), swing=0.3),
    "bag_front":   dict(base=((10, 25), (5, 15), (20, 40), (70, 95)), swing=0.0),
    "carry_both":  dict(base=((20, 40), (5, 15), (20, 40), (70, 100)), both=True, swing=0.0),
    "push":        dict(base=((35, 50), (5, 15), (10, 30), (25, 50)), both=True, swing=0.0),
    "handle":      dict(base=((20, 45), (5, 20), (20, 40), (70, 110)), both=True, swing=0.0,
                        osc=(0, (8, 18), (0.4, 1.5), "noise")),
    "talk":        dict(base=((10, 35), (8, 25), (10, 40), (50, 100)), both=True, swing=0.0,
                        osc=(3, (12, 25), (0.5, 2.5), "noise")),
    "wave":        dict(base=((20, 50), (95, 130), (-85, -65), (40, 90)), swing=0.0,
                        osc=(2, (18, 30), (1.5, 3.0), "sine"), gesture="greet"),
    "signal_go":   dict(base=((55, 85), (20, 40), (-10, 10), (10, 30)), swing=0.0,
                        osc=(1, (18, 30), (0.7, 1.5), "sine"), gesture="rightofway"),
    "signal_stop": dict(base=((70, 90), (5, 25), (-20, 0), (5, 20)), swing=0.0,
                        osc=(0, (2, 5), (0.5, 1.5), "noise"), gesture="yield"),
    "point":       dict(base=((70, 95), (15, 45), (-10, 10), (0, 12)), swing=0.0, gesture="other"),
    "reach":       dict(base=((5, 15), (5, 12), (0, 20), (10, 30)), swing=0.0,
                        osc=(0, (50, 85), (0.15, 0.4), "bumps")),
    "drink":       dict(base=((5, 15), (5, 15), (10, 25), (30, 50)), swing=0.0,
                        osc=(3, (80, 100), (0.12, 0.3), "bumps")),
    "swing":       dict(base=((-3, 5), (4, 10), (0, 15), (10, 25)), both=True, swing=0.0,
                        osc=(0, (15, 35), (0.7, 1.2), "swing")),
}  # fmt: skip
STAND_P = {"rest": 24, "pockets": 8, "crossed": 8, "phone_ear": 6, "phone_look": 10, "bag": 5,
           "bag_front": 4, "carry_both": 2, "handle": 6, "talk": 8, "wave": 4, "signal_go": 3,
           "signal_stop": 2, "point": 2, "reach": 3, "drink": 2, "swing": 5}  # fmt: skip
WALK_P = {"rest": 62, "pockets": 7, "phone_ear": 5, "phone_look": 7, "bag": 10, "bag_front": 3,
          "carry_both": 3, "push": 2, "talk": 1}  # fmt: skip


def _choice(rng, table):
    names = list(table)
    p = np.array([table[n] for n in names], float)
    return names[rng.choice(len(names), p=p / p.sum())]


def _segment(rng, name, t, fps):
    """Base (2,4) radians, oscillation (T,2,4), swing gain (2,), head pitch, gesture."""
    spec = SPEC[name]
    rest = np.array([rng.uniform(*r) for r in SPEC["rest"]["base"]])
    busy = np.array([[rng.uniform(*r) for r in spec["base"]] for _ in range(2)])
    side = rng.integers(0, 2)
    base = busy if spec.get("both") else np.where(np.arange(2)[:, None] == side, busy, rest)
    gain = np.full(2, spec["swing"]) if spec.get("both") else np.where(np.arange(2) == side, spec["swing"], 1.0)
    osc = np.zeros((len(t), 2, 4))
    if "osc" in spec:
        ch, amp, fr, kind = spec["osc"]
        a, f = D(rng.uniform(*amp)), rng.uniform(*fr)
        arms = [0, 1] if spec.get("both") else [side]
        if kind == "sine":
            osc[:, side, ch] = a * np.sin(2 * np.pi * f * t + rng.uniform(0, 6.3))
        elif kind == "swing":
            s = a * np.sin(2 * np.pi * f * t + rng.uniform(0, 6.3))
            sign = -1.0 if rng.random() < 0.6 else 1.0  # counter-phase like gait, or in phase
            osc[:, 0, 0], osc[:, 1, 0] = s, sign * s
            osc[:, :, 3] = 0.4 * osc[:, :, 0]
        elif kind == "bumps":
            ev = signals.renewal_events(rng, float(t[-1] - t[0]) + 1 / fps, 1 / f, 1.0) + t[0]
            b = signals.bumps(t, ev, np.full(len(ev), a), rng.uniform(0.8, 1.6, len(ev)))
            osc[:, side, ch] = b
            if ch == 0:  # reaching forward also straightens the elbow
                osc[:, side, 3] = -0.3 * b
        else:
            n = signals.lowfreq_noise(rng, t, fr[0], fr[1], n=5, channels=2)
            for k, arm in enumerate(arms):
                osc[:, arm, ch] = a * n[:, k]
                osc[:, arm, (ch + 1) % 4] = 0.5 * a * n[:, 1 - k]
    return D(base), osc, gain, D(spec.get("head", 0.0)), spec.get("gesture", "__undefined__")


def arm_activities(rng: np.random.Generator, t: np.ndarray, fps: float, standing: np.ndarray,
                   busy_walker: float = 1.0, force: str | None = None) -> dict:
    """Arm channels over a track, given a per-frame standing flag (planned, not the label).

    Returns sh_flex, sh_abd, sh_rot, elbow (T,2) radians, swing_gain (T,2), head_pitch (T,),
    gesture (T,) object array of JAAD hand_gesture values. force: one activity for all
    standing segments (used for figures).
    """
    T = len(t)
    bounds = [0]
    change = np.flatnonzero(np.diff(standing.astype(int))) + 1
    for lo, hi in zip(np.r_[0, change], np.r_[change, T]):
        if standing[lo]:  # standers change activity every few seconds
            cuts = lo + np.cumsum(rng.uniform(2.0, 8.0, size=int((hi - lo) / fps / 2) + 2) * fps)
            bounds += [int(c) for c in cuts if c < hi - fps]
        bounds.append(int(hi))
    bounds = sorted(set(bounds))
    base_ev, base_d, gain_d, head_d = [], [], [], []
    osc = np.zeros((T, 2, 4))
    gesture = np.full(T, "__undefined__", dtype=object)
    prev_b, prev_g, prev_h = None, None, 0.0
    for lo, hi in zip(bounds[:-1], bounds[1:]):
        walk_table = WALK_P if rng.random() < busy_walker else {"rest": 1}
        name = _choice(rng, STAND_P if standing[lo] else walk_table)
        name = force if (force and standing[lo]) else name
        b, o, g, h, ges = _segment(rng, name, t, fps)
        win = signals.min_jerk((t - t[lo]) / 0.5) * (1 - signals.min_jerk((t - t[hi - 1]) / 0.5 + 1))
        osc += o * win[:, None, None]
        if ges != "__undefined__":
            gesture[lo:hi] = ges
        t0 = t[lo] - 0.3 if prev_b is not None else t[0] - 1.0
        base_ev.append(t0)
        base_d.append(b.ravel() - (prev_b if prev_b is not None else 0))
        gain_d.append(g - (prev_g if prev_g is not None else 0))
        head_d.append(h - prev_h)
        prev_b, prev_g, prev_h = b.ravel(), g, h
    durs = rng.uniform(0.4, 0.9, size=len(base_ev))
    base = signals.steps(t, base_ev, np.array(base_d), durs).reshape(T, 2, 4)
    arm = base + osc
    return {
        "sh_flex": arm[:, :, 0], "sh_abd": arm[:, :, 1], "sh_rot": arm[:, :, 2],
        "elbow": np.clip(arm[:, :, 3], 0.0, D(150)),
        "swing_gain": signals.steps(t, base_ev, np.array(gain_d), durs),
        "head_pitch": signals.steps(t, base_ev, np.array(head_d), durs), "gesture": gesture,
    }  # fmt: skip
