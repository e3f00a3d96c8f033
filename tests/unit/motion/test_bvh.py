"""The BVH reader, joint maps and frame labels, on small BVH files the tests write."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pedstate.errors import InputError
from pedstate.motion import bvh, labels, maps
from tests.helpers.motion import figure_bvh


def chain(order: str, positions_everywhere: bool = False) -> str:
    """Root a (6 channels) -> b (offset 10 along x, rotations in ``order``) -> end (offset 0 0 5)."""
    pos = "Xposition Yposition Zposition "
    rot = " ".join(f"{a}rotation" for a in order)
    b_channels = f"CHANNELS 6 {pos}{rot}" if positions_everywhere else f"CHANNELS 3 {rot}"
    return (f"HIERARCHY\nROOT a\n{{\n OFFSET 0 0 0\n CHANNELS 6 {pos}Zrotation Xrotation Yrotation\n"
            f" JOINT b\n {{\n  OFFSET 10 0 0\n  {b_channels}\n  End Site\n  {{\n   OFFSET 0 0 5\n  }}\n }}\n}}\n")


def test_rotations_apply_in_the_listed_order_and_offsets_chain():
    # root at (1,2,3) turned 90 deg about z: its child at offset (10,0,0) lies at (1,12,3)
    text = chain("ZXY") + "MOTION\nFrames: 2\nFrame Time: 0.1\n1 2 3 90 0 0 0 0 0\n0 0 0 0 0 0 0 90 0\n"
    b = bvh.parse(text)
    pos, _ = bvh.forward_kinematics(b)
    assert b.names == ["a", "b", "b_end"] and b.parents == [-1, 0, 1] and b.fps == pytest.approx(10)
    np.testing.assert_allclose(pos[0], [[1, 2, 3], [1, 12, 3], [1, 12, 8]], atol=1e-9)
    # frame 2: b turned 90 deg about x: its end site (0,0,5) goes to (0,-5,0)
    np.testing.assert_allclose(pos[1, 2], [10, -5, 0], atol=1e-9)


@pytest.mark.parametrize("order", ["ZXY", "XYZ"])
def test_the_channel_order_is_the_order_of_rotation(order):
    angles = {"X": 30.0, "Y": -50.0, "Z": 70.0}
    values = " ".join(str(angles[a]) for a in order)
    b = bvh.parse(chain(order) + f"MOTION\nFrames: 1\nFrame Time: 0.01\n0 0 0 0 0 0 {values}\n")
    R = np.eye(3)
    for a in order:  # intrinsic: R = R_first @ R_second @ R_third
        R = R @ Rotation.from_euler(a.lower(), angles[a], degrees=True).as_matrix()
    np.testing.assert_allclose(bvh.forward_kinematics(b)[0][0, 2], [10, 0, 0] + R @ [0, 0, 5], atol=1e-9)


def test_position_channels_on_every_joint_replace_the_offset():
    """Blender exports (ReActIdle) write each joint's translation as channels: they are used as is."""
    text = chain("XYZ", positions_everywhere=True) + "MOTION\nFrames: 1\nFrame Time: 0.04\n0 0 0 0 0 0 7 1 0 0 0 0\n"
    np.testing.assert_allclose(bvh.forward_kinematics(bvh.parse(text))[0][0], [[0, 0, 0], [7, 1, 0], [7, 1, 5]])


@pytest.mark.parametrize("text,problem", [("HIERARCHY ROOT a { OFFSET 0 0 0 }", "no MOTION"),
                                          (chain("ZXY") + "MOTION\nFrames: 2\nFrame Time: 0.1\n1 2 3\n", "values")])
def test_a_broken_file_is_an_input_error(text, problem):
    with pytest.raises(InputError, match=problem):
        bvh.parse(text, "x.bvh")


def test_the_cmu_map_gives_metres_z_up_floor_zero_and_face_points_on_the_head(tmp_path):
    f = tmp_path / "still.bvh"
    f.write_text(figure_bvh(1.0, 0.0, 0.0))
    p = maps.to_points(bvh.read(f), maps.CMU)
    assert p.shape == (120, 19, 3)
    assert p[0, [17, 18], 2].min() == pytest.approx(0.0, abs=1e-6)  # toes on the floor
    np.testing.assert_allclose(p[0, 11] - p[0, 12], [0, 0.18, 0], atol=1e-9)  # left hip is +y (left)
    assert p[0, 15, 2] == pytest.approx(0.06, abs=1e-6) and p[0, 5, 2] == pytest.approx(0.06 + 0.84 + 0.05 + 0.48)
    nose, ears = p[0, 0], p[0, 3:5].mean(0)
    assert nose[0] - ears[0] == pytest.approx(0.11) and nose[2] > p[0, 5, 2]  # facing +x, above the shoulders


def test_labels_follow_the_stated_rules():
    T = 90
    t = np.arange(T) / 30
    base = np.zeros((T, 19, 3))
    base[:, :5, 2], base[:, 5:7, 2], base[:, 11:13, 2] = 1.6, 1.4, 0.9
    base[:, [5, 11], 1], base[:, [6, 12], 1] = 0.1, -0.1
    shuffle = base.copy()
    shuffle[..., 0] += 0.25 * t[:, None]  # between the standing and walking speeds: unlabelled
    assert (labels.frame_labels(shuffle) == labels.UNLABELLED).all()
    assert (labels.frame_labels(base) == labels.STANDING).all()
    bent = base.copy()
    bent[40:, :5, 2] = 1.0  # the head drops below 0.88 of its usual height
    lab = labels.frame_labels(bent)
    assert (lab[:25] == labels.STANDING).all() and (lab[40:] == labels.UNLABELLED).all()


def test_a_joint_jump_is_flagged_and_never_labelled():
    p = np.zeros((60, 19, 3))
    p[:, :5, 2], p[:, 5:7, 2], p[:, 11:13, 2] = 1.6, 1.4, 0.9
    p[:, 11, 1], p[:, 12, 1] = 0.1, -0.1
    p[30, 9, 0] = 0.5  # the left wrist away and back within a frame
    bad = labels.glitches(p, 30.0)
    assert bad[30] and not bad[:20].any()
    assert (labels.frame_labels(p, bad)[bad] == labels.UNLABELLED).all()
