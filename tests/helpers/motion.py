"""Small BVH files for the motion tests: a stick figure on the CMU rig's joint names."""

from __future__ import annotations

import numpy as np

# A stick figure with the CMU rig's joint names (centimetres, y up, facing +z).
FIGURE = [  # name, parent, offset (cm)
    ("hip", None, (0, 0, 0)), ("abdomen", "hip", (0, 20, 0)), ("neck", "abdomen", (0, 30, 0)),
    ("head", "neck", (0, 10, 0)), ("lShldr", "abdomen", (17, 28, 0)), ("lForeArm", "lShldr", (0, -28, 0)),
    ("lHand", "lForeArm", (0, -25, 0)), ("rShldr", "abdomen", (-17, 28, 0)), ("rForeArm", "rShldr", (0, -28, 0)),
    ("rHand", "rForeArm", (0, -25, 0)), ("lThigh", "hip", (9, -5, 0)), ("lShin", "lThigh", (0, -42, 0)),
    ("lFoot", "lShin", (0, -42, 0)), ("rThigh", "hip", (-9, -5, 0)), ("rShin", "rThigh", (0, -42, 0)),
    ("rFoot", "rShin", (0, -42, 0)),
]


def figure_bvh(seconds: float, speed_cm_s: float, swing_deg: float, fps: float = 120.0) -> str:
    """The figure walking along +z (legs swinging at 0.9 Hz), or standing (speed and swing 0)."""
    children = {n: [c for c, p, _ in FIGURE if p == n] for n, _, _ in FIGURE}
    offsets = {n: o for n, _, o in FIGURE}

    def joint(n, depth):
        pad = " " * depth
        head = f"{pad}{'ROOT' if depth == 0 else 'JOINT'} {n}\n{pad}{{\n{pad} OFFSET {' '.join(map(str, offsets[n]))}\n"
        ch = "6 Xposition Yposition Zposition Zrotation Xrotation Yrotation" if depth == 0 else "3 Zrotation Xrotation Yrotation"
        body = f"{pad} CHANNELS {ch}\n" + "".join(joint(c, depth + 1) for c in children[n])
        if not children[n]:
            body += f"{pad} End Site\n{pad} {{\n{pad}  OFFSET 0 -6 12\n{pad} }}\n"
        return head + body + f"{pad}}}\n"

    names = [n for n, _, _ in FIGURE]
    T = int(seconds * fps)
    t = np.arange(T) / fps
    rows = []
    for k in range(T):
        vals = [0.0, 93.0, speed_cm_s * t[k], 0.0, 0.0, 0.0]
        for n in names[1:]:
            swing = swing_deg * np.sin(2 * np.pi * 0.9 * t[k]) * {"lThigh": 1, "rThigh": -1}.get(n, 0)
            vals += [0.0, swing, 0.0]
        rows.append(" ".join(f"{v:.4f}" for v in vals))
    return "HIERARCHY\n" + joint("hip", 0) + f"MOTION\nFrames: {T}\nFrame Time: {1 / fps:.8f}\n" + "\n".join(rows) + "\n"
