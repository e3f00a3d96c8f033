"""Standing: postural sway, weight shifts, small steps in place, turning, head turns.

Why each term:
- Sway. Quiet standing is an inverted pendulum about the ankles: the centre of mass wanders
  ~5-10 mm RMS antero-posteriorly and ~3-6 mm medio-laterally, mostly below 1 Hz (Winter 1995,
  "Human balance and posture control during standing and walking", Gait & Posture 3:193;
  Collins & De Luca 1993). The feet stay put, so sway tilts the legs (ankle strategy).
- Weight shifts. Unconstrained standing is not quiet: people shift their weight from one leg to
  the other every few to tens of seconds, with the unloaded knee flexed and the pelvis dropping
  on that side (Duarte & Zatsiorsky 1999, "Patterns of center of pressure migration during
  prolonged unconstrained standing", Motor Control 3:12).
- Stance width. People stand with their feet anywhere from together to wide apart: the preferred
  heel separation in quiet standing averages about 0.17 m, with a wide spread between people
  (McIlroy & Maki 1997, "Preferred placement of the feet during quiet stance", Clin. Biomech.
  12:66), so a stander's ankles may be closer together than a walker's or far wider; the caller
  draws it (``stance_abduction``).
- Small steps and turns in place: repositioning a foot, turning to face traffic.
- Head turns: looking left/right at traffic, with ~0.5 s min-jerk head movements.
None of this moves the body's progress: the feet do not travel, which is what makes it standing.
"""

from __future__ import annotations

import numpy as np

from pedstate.synthetic import signals

D = np.deg2rad


def stance_width(rng: np.random.Generator, height: float) -> float:
    """A drawn ankle spacing, metres: 0.04-0.32 m for a person of 1.7 m (feet together to wide),
    in proportion to stature."""
    return float(rng.uniform(0.04, 0.32) * height / 1.7)


def stance_abduction(rng: np.random.Generator, hip_width: float, leg: float, height: float) -> float:
    """The static hip angle (abduction +, radians) that sets a stander's ankles one stance width
    (``stance_width``) apart."""
    return float(np.arctan2(stance_width(rng, height) - hip_width, 2 * leg))


def standing_posture(rng: np.random.Generator, t: np.ndarray, leg: float, style: dict, abduction: float) -> dict:
    """Leg, pelvis and trunk channels (radians; shift in metres) of a person standing all along;
    ``abduction``: the legs' static angle that sets the stance width (``stance_abduction``)."""
    T = len(t)
    dur = float(t[-1] - t[0]) + 1.0 / 30 if T else 0.0
    fidget = style.get("fidget", 1.0)
    # postural sway (body frame: x forward, y left)
    sway = signals.lowfreq_noise(rng, t, 0.05, 0.8, n=6, channels=2)
    sway *= np.array([rng.uniform(0.004, 0.010), rng.uniform(0.003, 0.006)]) * (0.7 + 0.6 * fidget)
    # weight shifts: w in [-1, 1], +1 = all weight on the left leg
    ev = signals.renewal_events(rng, dur, mean_gap=rng.uniform(3.0, 12.0) / fidget, min_gap=1.0)
    targets = rng.uniform(-1, 1, size=len(ev)) * (rng.random(len(ev)) < 0.8)
    w0 = rng.uniform(-0.8, 0.8)
    deltas = np.diff(np.r_[w0, targets])
    w = w0 + signals.steps(t, ev, deltas, rng.uniform(0.6, 1.4, size=len(ev)))
    shift = sway.copy()
    shift[:, 1] += w * rng.uniform(0.02, 0.045)
    # small steps in place (and turns): a foot lifted and set down, maybe rotating the body
    ev_s = signals.renewal_events(rng, dur, mean_gap=rng.uniform(6.0, 25.0) / fidget, min_gap=1.5)
    side = rng.integers(0, 2, size=len(ev_s))
    sdur = rng.uniform(0.6, 1.0, size=len(ev_s))
    hip_b = np.zeros((T, 2))
    knee_b = np.zeros((T, 2))
    for s in (0, 1):
        m = side == s
        hip_b[:, s] = signals.bumps(t, ev_s[m], D(rng.uniform(12, 25, size=m.sum())), sdur[m])
        knee_b[:, s] = signals.bumps(t, ev_s[m], D(rng.uniform(25, 45, size=m.sum())), sdur[m])
    turn = rng.normal(0, D(25), size=len(ev_s)) * (rng.random(len(ev_s)) < 0.5)
    heading_delta = signals.steps(t, ev_s, turn, sdur)
    width = abduction + signals.steps(
        t, ev_s, rng.normal(0, D(1.5), size=len(ev_s)), sdur)
    # unloaded leg: knee flexes, heel rises (ankle plantarflexes), pelvis drops on that side
    unl = np.stack([np.clip(-w, 0, 1), np.clip(w, 0, 1)], axis=1)  # weight on the other leg
    knee_u = D(rng.uniform(6, 18)) * unl
    base_knee = D(rng.uniform(0, 6))
    knee = base_knee + knee_u + knee_b
    hip = D(rng.uniform(0, 4)) + 0.5 * knee_u + hip_b - (shift[:, 0:1] / leg)
    ankle = -0.6 * knee_u + shift[:, 0:1] / leg - 0.3 * knee_b
    abd = width[:, None] + np.stack([-shift[:, 1], shift[:, 1]], 1) / leg
    return {
        "hip_flex": hip, "knee": knee, "ankle": ankle, "hip_abd": abd,
        "pelvis_obl": D(3.0) * w, "pelvis_rot": D(rng.uniform(-4, 4)) + 0 * t,
        "shift": shift, "heading_delta": heading_delta,
        "trunk_lean": D(rng.uniform(-1, 4)) + sway[:, 0] / (0.55 * leg / 0.491),
        "trunk_side": -D(1.5) * w,
    }  # fmt: skip


def head_turns(rng: np.random.Generator, t: np.ndarray, amplitude_deg: float,
               mean_gap: float) -> dict:
    """Head yaw/pitch (radians) from min-jerk turns between gaze targets (looking at traffic)."""
    dur = float(t[-1] - t[0]) + 1.0 / 30 if len(t) else 0.0
    ev = signals.renewal_events(rng, dur, mean_gap=mean_gap, min_gap=0.5)
    yaw_t = np.clip(rng.normal(0, D(amplitude_deg), size=len(ev)), -D(80), D(80))
    yaw_t[rng.random(len(ev)) < 0.35] = 0.0  # back to looking ahead
    y0 = rng.normal(0, D(amplitude_deg) / 3)
    yaw = y0 + signals.steps(t, ev, np.diff(np.r_[y0, yaw_t]), rng.uniform(0.35, 0.8, len(ev)))
    pitch_t = rng.normal(D(3), D(6), size=len(ev))
    p0 = D(3)
    pitch = p0 + signals.steps(t, ev, np.diff(np.r_[p0, pitch_t]), rng.uniform(0.35, 0.8, len(ev)))
    return {"head_yaw": yaw, "head_pitch": pitch}
