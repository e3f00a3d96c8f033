"""Joint maps: which joints of a BVH skeleton are the COCO-17 keypoints (and the toes).

A map names, for one rig, the joint at each of the 12 body keypoints (shoulders, elbows, wrists,
hips, knees, ankles) and each toe, the head joint, where the head's centre at eye level sits in
the head joint's frame, the file's length unit and which of its axes point up and forward in the
rest pose, and how much of each file's start to drop (CMU's blend out of a T-pose). Face points
(nose, eyes, ears) are not marked by mocap rigs: they are placed on the head as the generator
places them (``FACE``), turned with the head joint. The output is in metres, z up, x forward and
y left at the rest pose, floor at 0 (the lowest foot point of most frames).

A user's rig: a JSON file with the keys of ``JointMap`` (``joints`` maps every name of ``POINTS``
except the face points to a joint name; an End Site is ``<parent>_end``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pedstate.errors import InputError
from pedstate.motion.bvh import Bvh, forward_kinematics

COCO17 = ("nose", "left_eye", "right_eye", "left_ear", "right_ear", "left_shoulder", "right_shoulder",
          "left_elbow", "right_elbow", "left_wrist", "right_wrist", "left_hip", "right_hip", "left_knee",
          "right_knee", "left_ankle", "right_ankle")
POINTS = COCO17 + ("left_toe", "right_toe")  # what the library stores per frame
BODY = POINTS[5:]  # the points a map names joints for
# Face points about the head's centre at eye level, head frame (x forward, y left, z up), metres for a 1.75 m
# adult: the same template as the generator's figure (pedstate.synthetic.skeleton).
FACE = np.array([(0.105, 0.0, -0.035), (0.085, 0.032, 0.0), (0.085, -0.032, 0.0),
                 (-0.005, 0.075, -0.015), (-0.005, -0.075, -0.015)])
AXES = {"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1)}


@dataclass(frozen=True)
class JointMap:
    name: str
    joints: dict  # POINTS[5:] name -> joint name
    head: str  # the head joint
    head_centre: tuple  # the head's centre at eye level (behind the eyes) in the head joint's frame, file units
    scale: float = 1.0  # file units -> metres
    up: str = "y"  # file axis up in the rest pose ("-z" etc. allowed)
    forward: str = "z"  # file axis the figure faces in the rest pose
    blend_in: float = 0.0  # seconds at the start of every file to drop (CMU: out of a T-pose)

    def axes(self) -> np.ndarray:
        """Rows: the file's forward, left and up vectors; M @ v turns a file vector into the output frame."""
        def vec(s):
            sign = -1.0 if s.startswith("-") else 1.0
            return sign * np.array(AXES[s.lstrip("+-").lower()], float)
        f, u = vec(self.forward), vec(self.up)
        return np.stack([f, np.cross(u, f), u])


CMU = JointMap(
    name="cmu",  # B. Hahne's Daz-friendly conversion of the CMU database: one figure, centimetres
    joints={"left_shoulder": "lShldr", "right_shoulder": "rShldr", "left_elbow": "lForeArm",
            "right_elbow": "rForeArm", "left_wrist": "lHand", "right_wrist": "rHand", "left_hip": "lThigh",
            "right_hip": "rThigh", "left_knee": "lShin", "right_knee": "rShin", "left_ankle": "lFoot",
            "right_ankle": "rFoot", "left_toe": "lFoot_end", "right_toe": "rFoot_end"},
    head="head", head_centre=(0.24, 8.05, 1.0), scale=0.01, up="y", forward="z", blend_in=0.1,
)
REACTIDLE = JointMap(
    name="reactidle",  # ReActIdle's Blender-exported skeletons (one per performer), metres
    joints={"left_shoulder": "upper_arm.L", "right_shoulder": "upper_arm.R", "left_elbow": "forearm.L",
            "right_elbow": "forearm.R", "left_wrist": "forearm.L_end", "right_wrist": "forearm.R_end",
            "left_hip": "thigh.L", "right_hip": "thigh.R", "left_knee": "shin.L", "right_knee": "shin.R",
            "left_ankle": "foot.L", "right_ankle": "foot.R", "left_toe": "foot.L_end", "right_toe": "foot.R_end"},
    head="face", head_centre=(0.0, 0.0, 0.0), scale=1.0, up="y", forward="z",
)
MAPS = {"cmu": CMU, "reactidle": REACTIDLE}


def load_map(spec: str) -> JointMap:
    """A shipped map by name (``cmu``, ``reactidle``) or a user's JSON file."""
    if spec in MAPS:
        return MAPS[spec]
    path = Path(spec)
    try:
        raw = json.loads(path.read_text())
    except OSError as err:
        raise InputError(spec, "map", f"neither a shipped map ({', '.join(MAPS)}) nor a readable file ({err.strerror})",
                         "pass --map cmu, --map reactidle or a JSON joint map") from None
    except ValueError as err:
        raise InputError(spec, "map", f"not JSON ({err})", "see pedstate/motion/maps.py for the keys") from None
    missing = [k for k in ("joints", "head", "head_centre") if k not in raw]
    if missing:
        raise InputError(spec, "map", f"missing keys {missing}", "see pedstate/motion/maps.py JointMap")
    lost = [p for p in BODY if p not in raw["joints"]]
    if lost:
        raise InputError(spec, "joints", f"no joint named for {lost}", f"map each of {list(BODY)}")
    known = {"name", "joints", "head", "head_centre", "scale", "up", "forward", "blend_in"}
    return JointMap(**{"name": path.stem, **{k: v for k, v in raw.items() if k in known}})


def check_map(b: Bvh, m: JointMap, path) -> None:
    """Every joint the map names is in the file, or an InputError listing those that are not."""
    missing = sorted({j for j in [*m.joints.values(), m.head] if j not in b.names})
    if missing:
        raise InputError(path, "HIERARCHY", f"no joint {missing} of map {m.name!r} (the file has {b.names[:8]}...)",
                         "choose the map of this rig (--map), or write a JSON map for it")


def to_points(b: Bvh, m: JointMap, path="<bvh>") -> np.ndarray:
    """(T, 19, 3) POINTS in metres, z up, floor at 0, at the file's frame rate.

    The floor is the 20th percentile over frames of the lowest toe or ankle point: the ground a
    standing or walking performer's feet keep returning to (a file's root height is arbitrary).
    """
    check_map(b, m, path)
    pos, rot = forward_kinematics(b)
    M = m.axes()
    world = np.einsum("ij,tkj->tki", M, pos) * m.scale
    out = np.zeros((len(pos), len(POINTS), 3))
    for k, name in enumerate(BODY, start=5):
        out[:, k] = world[:, b.index(m.joints[name])]
    h = b.index(m.head)
    R = np.einsum("ij,tjk,kl->til", M, rot[:, h], M.T)  # the head's orientation in the output frame
    eye = world[:, h] + np.einsum("tij,j->ti", R, M @ np.asarray(m.head_centre, float)) * m.scale
    out[:, :5] = eye[:, None] + np.einsum("tij,kj->tki", R, FACE)
    feet = out[:, [15, 16, 17, 18], 2].min(1)
    out[..., 2] -= np.percentile(feet, 20)
    return out
