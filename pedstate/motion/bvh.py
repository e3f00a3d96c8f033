"""A BVH reader and its forward kinematics, for any skeleton.

BVH (Biovision Hierarchy) is a text file: a HIERARCHY of joints, each with an OFFSET from its
parent and the CHANNELS it animates, then MOTION, one line of channel values per frame. A joint's
local transform is its translation (the OFFSET, or its position channels where it has them, as
Blender-exported files such as ReActIdle's have on every joint) followed by its rotation channels
applied in the order they are listed (``Zrotation Xrotation Yrotation``: R = Rz @ Rx @ Ry, in
degrees). An ``End Site`` is a joint without channels, named ``<parent>_end`` here.

The small BVH parsers on PyPI either stop at parsing (``bvh``: per-value string look-ups, no
kinematics) or compute each frame in Python objects through a transform library of their own
(``bvhio``); recordings of 100,000 frames need the kinematics vectorised over frames, which is a
few lines of NumPy and scipy's rotations, so the reader is the project's own.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from pedstate.errors import InputError


@dataclass
class Bvh:
    """One parsed file. ``channels[j]`` lists joint j's channel names, ``columns[j]`` their
    columns in ``motion`` (T, C); parents[j] < j (-1 for the root)."""

    names: list[str]
    parents: list[int]
    offsets: np.ndarray  # (J, 3)
    channels: list[list[str]]
    columns: list[list[int]]
    motion: np.ndarray  # (T, C)
    frame_time: float

    @property
    def fps(self) -> float:
        return 1.0 / self.frame_time

    def index(self, name: str) -> int:
        return self.names.index(name)


def parse(text: str, path: str | Path = "<bvh>") -> Bvh:
    """A BVH file's text -> Bvh; a malformed file is an InputError naming what is wrong.

    >>> b = parse("HIERARCHY ROOT a { OFFSET 0 0 0 CHANNELS 3 Xposition Yposition Zposition "
    ...           "End Site { OFFSET 0 1 0 } } MOTION Frames: 1 Frame Time: 0.5 1 2 3")
    >>> b.names, b.parents, b.fps, b.motion.tolist()
    (['a', 'a_end'], [-1, 0], 2.0, [[1.0, 2.0, 3.0]])
    """
    head, sep, body = text.partition("MOTION")
    if not sep:
        raise InputError(path, "MOTION", "no MOTION section", "is this a BVH file?")
    tok = head.split()
    names, parents, offsets, channels, columns = [], [], [], [], []
    stack: list[int] = []
    ncol, i, last = 0, 0, -1
    try:
        while i < len(tok):
            t = tok[i]
            if t in ("ROOT", "JOINT"):
                names.append(tok[i + 1])
                parents.append(stack[-1] if stack else -1)
                offsets.append([0.0, 0.0, 0.0])
                channels.append([])
                columns.append([])
                last = len(names) - 1
                i += 2
            elif t == "End":  # End Site
                names.append(f"{names[stack[-1]]}_end")
                parents.append(stack[-1])
                offsets.append([0.0, 0.0, 0.0])
                channels.append([])
                columns.append([])
                last = len(names) - 1
                i += 2
            elif t == "{":
                stack.append(last)
                i += 1
            elif t == "}":
                stack.pop()
                i += 1
            elif t == "OFFSET":
                offsets[stack[-1]] = [float(v) for v in tok[i + 1:i + 4]]
                i += 4
            elif t == "CHANNELS":
                n = int(tok[i + 1])
                channels[stack[-1]] = tok[i + 2:i + 2 + n]
                columns[stack[-1]] = list(range(ncol, ncol + n))
                ncol += n
                i += 2 + n
            else:
                i += 1
    except (IndexError, ValueError) as err:
        raise InputError(path, "HIERARCHY", f"cannot be read ({err})", "check the file is a complete BVH") from None
    if not names:
        raise InputError(path, "HIERARCHY", "no ROOT joint", "is this a BVH file?")
    m = re.match(r"\s*Frames:\s*(\d+)\s*Frame\s+Time:\s*(\S+)", body)
    try:
        frames, frame_time = int(m.group(1)), float(m.group(2))
        motion = np.array(body[m.end():].split(), dtype=np.float64)
    except (AttributeError, ValueError) as err:
        raise InputError(path, "MOTION", f"cannot be read ({err})", "check the Frames: and Frame Time: lines") from None
    if motion.size != frames * ncol or frame_time <= 0:
        raise InputError(path, "MOTION", f"{motion.size} values for {frames} frames of {ncol} channels"
                         f" (frame time {frame_time})", "the file is truncated or its channels do not match")
    return Bvh(names, parents, np.array(offsets), channels, columns, motion.reshape(frames, ncol), frame_time)


def read(path: str | Path) -> Bvh:
    """Parse the BVH file at ``path``."""
    try:
        text = Path(path).read_text(errors="replace")
    except OSError as err:
        raise InputError(path, "file", f"cannot be read ({err.strerror})", "pass a readable .bvh file") from None
    return parse(text, path)


def local_transforms(b: Bvh, j: int) -> tuple[np.ndarray, np.ndarray]:
    """Joint j's translation (T,3) and rotation matrices (T,3,3) relative to its parent."""
    T = len(b.motion)
    trans = np.broadcast_to(b.offsets[j], (T, 3)).copy()
    axes, cols = "", []
    for name, col in zip(b.channels[j], b.columns[j]):
        kind, axis = name[1:], name[0].upper()
        if kind == "position":
            trans[:, "XYZ".index(axis)] = b.motion[:, col]
        elif kind == "rotation":
            axes += axis
            cols.append(col)
    if not axes:
        return trans, np.broadcast_to(np.eye(3), (T, 3, 3))
    rot = Rotation.from_euler(axes, b.motion[:, cols], degrees=True).as_matrix()  # intrinsic, listed order
    return trans, rot


def forward_kinematics(b: Bvh) -> tuple[np.ndarray, np.ndarray]:
    """World positions (T,J,3) and orientations (T,J,3,3) of every joint, in the file's units and axes.

    >>> b = parse("HIERARCHY ROOT a { OFFSET 0 0 0 CHANNELS 3 Zrotation Xrotation Yrotation "
    ...           "End Site { OFFSET 1 0 0 } } MOTION Frames: 1 Frame Time: 1 90 0 0")
    >>> np.round(forward_kinematics(b)[0][0], 6).tolist()  # 90 deg about z turns x into y
    [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
    """
    T, J = len(b.motion), len(b.names)
    pos, rot = np.zeros((T, J, 3)), np.zeros((T, J, 3, 3))
    for j in range(J):
        t, r = local_transforms(b, j)
        p = b.parents[j]
        if p < 0:
            pos[:, j], rot[:, j] = t, r
        else:
            pos[:, j] = pos[:, p] + np.einsum("tij,tj->ti", rot[:, p], t)
            rot[:, j] = rot[:, p] @ r
    return pos, rot
