"""Anthropometric 3D skeleton and its forward kinematics (COCO-17 joints plus box landmarks).

Segment proportions are fractions of body height H from Winter, "Biomechanics and Motor Control
of Human Movement" (4th ed., 2009, Fig. 4.1, after Drillis & Contini 1966): eye height 0.936H,
chin 0.870H, shoulder 0.818H, hip (greater trochanter) 0.530H, knee 0.285H, ankle 0.039H; upper
arm 0.186H, forearm 0.146H, hand 0.108H, thigh 0.245H, shank 0.246H, foot 0.152H; shoulder
breadth 0.259H, hip breadth 0.191H. Joint centres sit inside the body outline, so the keypoint
spacings are narrower than the breadths (hip joint centres ~0.11H apart, shoulder keypoints ~0.21H).
Children (H < 1.5 m) get a relatively larger head and shorter legs (head ~1/6 of stature at age
5 versus ~1/7.5 in adults; e.g. Snyder et al. 1977, "Anthropometry of infants, children and
youths", UM-HSRI-77-17).

Frames: the body frame is x forward, y left, z up. World is x right (image right), y away from
the camera (depth), z up; a heading of 0 walks towards image right, +pi/2 away from the camera.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

EXTRA = ("head_top", "l_heel", "l_toe", "r_heel", "r_toe", "l_hand", "r_hand")


@dataclass(frozen=True)
class Body:
    """Segment lengths in metres for one person."""

    height: float
    head: float      # chin to vertex
    neck: float      # shoulder line to eye line
    torso: float     # hip joints to shoulder line
    thigh: float
    shank: float
    ankle: float     # ankle joint above the sole
    foot: float
    upper_arm: float
    forearm: float
    hand: float
    hip_width: float       # between hip joint keypoints
    shoulder_width: float  # between shoulder keypoints
    face: float            # scale of nose / eye / ear offsets

    @classmethod
    def from_height(cls, H: float) -> Body:
        """The average proportions of one stature (see ``sample`` for a person's own)."""
        c = float(np.clip((1.5 - H) / 0.5, 0.0, 1.0))  # 0 adult .. 1 small child
        head = 0.130 * H * (1 + 0.35 * c)
        leg = 0.491 * H * (1 - 0.06 * c)  # hip joint to ankle
        ankle = 0.039 * H
        neck = 0.118 * H * (1 - 0.3 * c)
        eye = H - 0.5 * head  # eye line roughly halfway up the head
        torso = eye - neck - leg - ankle
        return cls(
            height=H, head=head, neck=neck, torso=torso, thigh=leg * 0.499, shank=leg * 0.501,
            ankle=ankle, foot=0.152 * H, upper_arm=0.186 * H, forearm=0.146 * H, hand=0.108 * H,
            hip_width=0.11 * H, shoulder_width=0.21 * H * (1 - 0.1 * c), face=head / 0.130 / 1.75,
        )  # fmt: skip

    @classmethod
    def sample(cls, rng: np.random.Generator, H: float) -> Body:
        """One person's proportions, as a pose estimator or a motion-capture skeleton marks them.

        Where a keypoint sits differs between conventions as much as between people: human
        annotators (COCO) mark the outside of the shoulder, near the acromion, whose breadth is
        ~0.23 of stature (biacromial breadth, SD ~5%; Gordon et al. 2014, ANSUR II); skeletons
        put the glenohumeral joint centre several centimetres further in, and retargeted
        animation skeletons narrower still; hip keypoints range from the hip joint centres (~0.1
        of stature apart) to the outline of the pelvis. So the shoulder spacing varies on its own
        over 0.12-0.24 of stature and the hip spacing over 0.09-0.15, segment lengths by the ~5%
        coefficient of variation of limb lengths at one stature, and the thigh/shank split of the
        leg by +-4%. A model that reads narrow shoulders as a side
        view, where a stride would show, would otherwise call a narrow-shouldered walker seen
        head-on standing.
        """
        b = cls.from_height(H)
        seg = lambda: float(np.clip(rng.normal(1.0, 0.05), 0.88, 1.12))
        leg, split = b.thigh + b.shank, rng.uniform(0.46, 0.54)
        torso = b.torso * seg()
        return replace(
            b, shoulder_width=b.shoulder_width * rng.uniform(0.55, 1.15), hip_width=b.hip_width * rng.uniform(0.85, 1.35),
            torso=torso, neck=b.neck + b.torso - torso, thigh=leg * split, shank=leg * (1 - split),
            upper_arm=b.upper_arm * seg(), forearm=b.forearm * seg(),
        )  # fmt: skip


def rx(a):
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    return np.stack([o, z, z, z, c, -s, z, s, c], -1).reshape(a.shape + (3, 3))


def ry(a):
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    return np.stack([c, z, s, z, o, z, -s, z, c], -1).reshape(a.shape + (3, 3))


def rz(a):
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    return np.stack([c, -s, z, s, c, z, z, z, o], -1).reshape(a.shape + (3, 3))


def _apply(R, v):
    """R (T,3,3) times a vector v (3,) or (T,3)."""
    return np.einsum("tij,tj->ti", R, np.broadcast_to(v, R.shape[:-1]))


DOWN = np.array([0.0, 0.0, -1.0])


def contact_height(extra: np.ndarray, contact=None) -> np.ndarray:
    """Height (T,) of the lowest heel/toe point among the legs allowed to bear weight.

    contact (T,2) bool [left, right] marks the stance legs (from the gait phase); without it any
    foot may touch. Excluding the swing foot matters: rigid-segment models let the swing toe dip
    a centimetre or two below the stance sole around mid-swing, where real toe clearance is a
    tight ~1-2 cm (Winter 1992, Phys. Ther. 72:45).
    """
    z = extra[:, 1:5, 2]
    if contact is not None:
        z = np.where(np.repeat(contact, 2, axis=1), z, np.inf)
    return z.min(axis=1)


def leg_points(body: Body, ch: dict, Rp: np.ndarray) -> list:
    """[(hip, knee, ankle, heel, toe)] for the left and right leg, relative to the pelvis centre;
    Rp (T,3,3) is the pelvis orientation."""
    legs = []
    for side, sgn in ((0, 1.0), (1, -1.0)):  # left (+y), right (-y)
        hip = _apply(Rp, np.array([0.0, sgn * body.hip_width / 2, 0.0]))
        Rth = Rp @ rx(sgn * ch["hip_abd"][:, side]) @ ry(-ch["hip_flex"][:, side])
        if "hip_rot" in ch:  # axial rotation of the thigh, internal +: a flexed knee then points in/out
            Rth = Rth @ rz(-sgn * ch["hip_rot"][:, side])
        knee = hip + body.thigh * _apply(Rth, DOWN)
        Rsh = Rth @ ry(ch["knee"][:, side])
        ankle = knee + body.shank * _apply(Rsh, DOWN)
        Rf = Rsh @ ry(-ch["ankle"][:, side])
        heel = ankle + _apply(Rf, np.array([-0.22 * body.foot, 0.0, -body.ankle]))
        toe = ankle + _apply(Rf, np.array([0.78 * body.foot, 0.0, -body.ankle]))
        legs.append((hip, knee, ankle, heel, toe))
    return legs


def pelvis_rotation(ch: dict, heading) -> np.ndarray:
    return rz(heading) @ rz(ch["pelvis_rot"]) @ rx(ch["pelvis_obl"])


def forward_kinematics(body: Body, ch: dict) -> dict:
    """Joint angles (radians, arrays over T frames) -> world joint positions.

    ch keys: root (T,2) pelvis ground position, heading (T,), pelvis_rot, pelvis_obl, trunk_lean,
    trunk_side, trunk_twist, head_yaw, head_pitch (T,); bilateral (T,2) [left, right]: hip_flex,
    hip_abd, knee, ankle, sh_flex, sh_abd, sh_rot (internal +), elbow; optional hip_rot (internal +).
    Optional contact (T,2) bool: legs allowed to bear weight (see contact_height).
    Returns coco (T,17,3), extra (T,7,3) named in EXTRA, head_fwd (T,3), body_fwd (T,3).
    The pelvis height comes from ground contact: the lowest heel/toe point touches z = 0, which
    produces the vertical bob of gait and heel rise at push-off without a separate model.
    """
    T = len(ch["heading"])
    Rb = rz(ch["heading"])
    Rp = pelvis_rotation(ch, ch["heading"])
    Rt = Rb @ rz(ch["trunk_twist"]) @ rx(ch["trunk_side"]) @ ry(ch["trunk_lean"])
    Rh = Rt @ rz(ch["head_yaw"]) @ ry(ch["head_pitch"])
    out = {}
    legs = leg_points(body, ch, Rp)
    arms = []
    neck = _apply(Rt, np.array([0.0, 0.0, body.torso]))
    for side, sgn in ((0, 1.0), (1, -1.0)):
        sh = neck + _apply(Rt, np.array([0.0, sgn * body.shoulder_width / 2, -0.01 * body.height]))
        Rua = (Rt @ rx(sgn * ch["sh_abd"][:, side]) @ ry(-ch["sh_flex"][:, side])
               @ rz(-sgn * ch["sh_rot"][:, side]))  # fmt: skip
        elbow = sh + body.upper_arm * _apply(Rua, DOWN)
        Rfa = Rua @ ry(-ch["elbow"][:, side])
        fa = _apply(Rfa, DOWN)
        wrist = elbow + body.forearm * fa
        arms.append((sh, elbow, wrist, wrist + 0.6 * body.hand * fa))
    eye_c = neck + _apply(Rt, np.array([0.0, 0.0, body.neck]))
    f = body.face
    face = [_apply(Rh, np.array(v) * f) for v in (
        (0.105, 0.0, -0.035), (0.085, 0.032, 0.0), (0.085, -0.032, 0.0),
        (-0.005, 0.075, -0.015), (-0.005, -0.075, -0.015))]  # fmt: skip
    face = [eye_c + v for v in face]
    head_top = eye_c + _apply(Rh, np.array([-0.01, 0.0, 0.5 * body.head]))
    coco = np.stack(
        face + [arms[0][0], arms[1][0], arms[0][1], arms[1][1], arms[0][2], arms[1][2],
                legs[0][0], legs[1][0], legs[0][1], legs[1][1], legs[0][2], legs[1][2]], axis=1)  # fmt: skip
    extra = np.stack([head_top, legs[0][3], legs[0][4], legs[1][3], legs[1][4], arms[0][3], arms[1][3]], 1)
    lift = -contact_height(extra, ch.get("contact"))
    offset = np.zeros((T, 1, 3))
    offset[:, 0, :2] = ch["root"]
    offset[:, 0, 2] = lift
    out["coco"] = coco + offset
    out["extra"] = extra + offset
    out["head_fwd"] = _apply(Rh, np.array([1.0, 0.0, 0.0]))
    out["body_fwd"] = _apply(Rb, np.array([1.0, 0.0, 0.0]))
    return out
