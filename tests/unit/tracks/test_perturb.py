"""Each perturbation of the robustness report does what its name says, and at its ``none`` size
changes nothing; grouping, retiming and relabelling of the reader's detections."""

from __future__ import annotations

import numpy as np
import pytest

from pedstate.tracks.detections import Detection
from pedstate.tracks.keypoints import FLIP_PERM, J
from pedstate.tracks.perturb import (FACE, HIPS, LIMBS, PERTURBATIONS, SETS, SHOULDERS, Poses, Scene, names, noise_sd,
                                     perturb_detections, relabelled, torso_vector)
from tests.helpers.files import people
from tests.helpers.tracks import make_track

RNG = 0


def poses(T: int = 60, walking: bool = True, seed: int = 0, **kw) -> Poses:
    t = make_track(T, walking=walking, seed=seed, **kw)
    return Poses(t.frames, t.keypoints, t.boxes, np.linspace(1.0, 3.0, T))


def run(name: str, p: Poses, seed: int = RNG, scene: Scene = Scene()) -> Poses:
    return PERTURBATIONS[name](p, np.random.default_rng(seed), scene)


def spacing(kp, pair):
    return np.linalg.norm(kp[:, pair[0], :2] - kp[:, pair[1], :2], axis=-1)


def midpoint(kp, pair):
    return kp[:, list(pair), :2].mean(1)


def others(*groups):
    taken = {j for g in groups for j in g}
    return [j for j in range(17) if j not in taken]


@pytest.mark.parametrize("name", list(PERTURBATIONS))
def test_size_none_changes_nothing_byte_for_byte(name):
    p = poses()
    out = PERTURBATIONS[name].zero()(p, np.random.default_rng(RNG))
    for a, b in zip(p, out):
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes()


@pytest.mark.parametrize("name", list(PERTURBATIONS))
def test_every_perturbation_changes_something_and_keeps_dtypes(name):
    p = poses()
    out = run(name, p)
    assert out.keypoints.dtype == np.float32 and out.boxes.dtype == np.float32 and out.frames.dtype == np.int64
    changed = [len(a) != len(b) or not np.array_equal(a, b) for a, b in zip(p, out)]
    assert any(changed), name


@pytest.mark.parametrize("name,pair,factor", [("hip_narrow", HIPS, 0.7), ("hip_wide", HIPS, 1.3),
                                              ("shoulder_narrow", SHOULDERS, 0.75), ("shoulder_wide", SHOULDERS, 1.3)])
def test_widths_scale_the_spacing_about_an_unmoved_midpoint(name, pair, factor):
    p = poses()
    out = run(name, p)
    assert spacing(out.keypoints, pair) == pytest.approx(factor * spacing(p.keypoints, pair), rel=1e-5)
    assert midpoint(out.keypoints, pair) == pytest.approx(midpoint(p.keypoints, pair), abs=1e-3)
    rest = others(pair)
    assert np.array_equal(out.keypoints[:, rest], p.keypoints[:, rest])
    assert np.array_equal(out.keypoints[..., 2], p.keypoints[..., 2])


def test_both_narrow_is_hips_and_shoulders_narrow():
    p = poses()
    out = run("both_narrow", p)
    assert spacing(out.keypoints, HIPS) == pytest.approx(0.7 * spacing(p.keypoints, HIPS), rel=1e-5)
    assert spacing(out.keypoints, SHOULDERS) == pytest.approx(0.75 * spacing(p.keypoints, SHOULDERS), rel=1e-5)


def test_a_width_needs_both_keypoints_present():
    p = poses(10)
    kp = p.keypoints.copy()
    kp[:5, J["l_hip"], 2] = 0.0
    out = run("hip_wide", p._replace(keypoints=kp))
    assert np.array_equal(out.keypoints[:5], kp[:5]) and not np.array_equal(out.keypoints[5:], kp[5:])


@pytest.mark.parametrize("name,factor", [("limbs_long", 1.15), ("limbs_short", 0.85)])
def test_limbs_scale_each_segment_about_its_proximal_joint(name, factor):
    p = poses()
    out = run(name, p)
    for a, b, c in LIMBS:
        for u, v in ((a, b), (b, c)):
            before = p.keypoints[:, v, :2] - p.keypoints[:, u, :2]
            after = out.keypoints[:, v, :2] - out.keypoints[:, u, :2]
            assert after == pytest.approx(factor * before, abs=1e-3)  # longer or shorter, same direction
        assert np.array_equal(out.keypoints[:, a], p.keypoints[:, a])  # shoulders and hips stay
    rest = others(*[chain[1:] for chain in LIMBS])
    assert np.array_equal(out.keypoints[:, rest], p.keypoints[:, rest])
    lowered = out.keypoints[..., 1].max(1) - p.keypoints[..., 1].max(1)  # the feet, by (factor - 1) x 80 px
    assert np.abs(lowered) == pytest.approx(np.full(len(lowered), abs(factor - 1) * 80), abs=3)
    assert out.boxes[:, 3] - p.boxes[:, 3] == pytest.approx(lowered, abs=1e-3)  # the box's bottom follows them
    assert out.boxes[:, 1] == pytest.approx(p.boxes[:, 1], abs=1e-3)  # the head stays


@pytest.mark.parametrize("name,factor", [("torso_long", 1.15), ("torso_short", 0.85)])
def test_torso_scales_hips_to_shoulders_and_carries_the_upper_body(name, factor):
    p = poses()
    out = run(name, p)
    v0, _ = torso_vector(p.keypoints.astype(np.float64))
    v1, _ = torso_vector(out.keypoints.astype(np.float64))
    assert v1 == pytest.approx(factor * v0, abs=1e-3)
    upper = [J[n] for n in ("nose", "l_eye", "r_eye", "l_ear", "r_ear", "l_shoulder", "r_shoulder", "l_elbow",
                            "r_elbow", "l_wrist", "r_wrist")]
    lower = others(upper)
    assert np.array_equal(out.keypoints[:, lower], p.keypoints[:, lower])  # hips and legs stay
    shift = out.keypoints[:, upper, :2] - p.keypoints[:, upper, :2]
    assert shift == pytest.approx(np.repeat(((factor - 1) * v0)[:, None], len(upper), 1), abs=1e-3)


def test_outline_hips_are_wider_and_higher_by_the_stated_rule():
    p = poses()
    out = run("hips_outline", p)
    v, _ = torso_vector(p.keypoints.astype(np.float64))
    assert spacing(out.keypoints, HIPS) == pytest.approx(1.25 * spacing(p.keypoints, HIPS), rel=1e-5)
    assert midpoint(out.keypoints, HIPS) == pytest.approx(midpoint(p.keypoints, HIPS) + 0.1 * v, abs=1e-3)
    assert (midpoint(out.keypoints, HIPS)[:, 1] < midpoint(p.keypoints, HIPS)[:, 1]).all()  # up: y is down
    assert np.array_equal(out.boxes, p.boxes)  # a keypoint convention, not a body: the box stays


def test_no_face_zeroes_face_confidence_only():
    p = poses()
    out = run("no_face", p)
    assert (out.keypoints[:, FACE, 2] == 0).all()
    keep = others(FACE)
    assert np.array_equal(out.keypoints[:, keep], p.keypoints[:, keep])
    assert np.array_equal(out.keypoints[:, FACE, :2], p.keypoints[:, FACE, :2]) and np.array_equal(out.boxes, p.boxes)


@pytest.mark.parametrize("seed", range(5))
def test_leg_missing_drops_one_knee_and_ankle_for_one_second(seed):
    p = poses(100)
    out = run("leg_missing", p, seed, Scene(fps=30.0))
    gone = out.keypoints[..., 2] == 0
    sides = [s for s in "lr" if gone[:, J[f"{s}_knee"]].any()]
    assert len(sides) == 1
    knee, ankle = J[f"{sides[0]}_knee"], J[f"{sides[0]}_ankle"]
    rows = np.flatnonzero(gone[:, knee])
    assert len(rows) == 30 and np.array_equal(rows, np.arange(rows[0], rows[0] + 30))
    assert np.array_equal(gone[:, ankle], gone[:, knee])
    assert gone.sum() == 60 and np.array_equal(out.keypoints[..., :2], p.keypoints[..., :2])


def test_leg_missing_covers_a_track_shorter_than_a_second_whole():
    out = run("leg_missing", poses(12))
    assert (out.keypoints[..., 2] == 0).sum() == 24


def test_jitter_x2_doubles_the_tracks_own_noise():
    rng = np.random.default_rng(3)
    base = poses(600, walking=False)
    kp = base.keypoints.copy()
    kp[..., :2] = kp[0, :, :2] + rng.normal(0, 2.0, kp[..., :2].shape)  # still, with 2 px white noise
    p = base._replace(keypoints=kp.astype(np.float32))
    before = noise_sd(p.frames, p.keypoints.astype(np.float64))
    after = noise_sd(p.frames, run("jitter_x2", p).keypoints)
    assert before == pytest.approx(np.full(17, 2.0), rel=0.12)
    assert after / before == pytest.approx(np.full(17, 2.0), rel=0.12)


def test_jitter_moves_only_present_keypoints():
    p = poses()
    kp = p.keypoints.copy()
    kp[:, J["nose"], 2] = 0.0
    out = run("jitter_x2", p._replace(keypoints=kp))
    assert np.array_equal(out.keypoints[:, J["nose"]], kp[:, J["nose"]])
    assert not np.array_equal(out.keypoints[:, J["l_knee"]], kp[:, J["l_knee"]])
    assert np.array_equal(out.keypoints[..., 2], kp[..., 2])


def test_mirrored_swaps_sides_and_twice_is_identity():
    p, scene = poses(), Scene(image_width=1280.0)
    once = run("mirrored", p, scene=scene)
    assert once.keypoints[:, J["l_ankle"], 0] == pytest.approx(1280.0 - p.keypoints[:, J["r_ankle"], 0], abs=1e-3)
    assert np.array_equal(once.keypoints[..., 2], p.keypoints[:, FLIP_PERM, 2])
    assert once.boxes[:, 0] == pytest.approx(1280.0 - p.boxes[:, 2], abs=1e-3)
    twice = run("mirrored", once, scene=scene)
    assert twice.keypoints == pytest.approx(p.keypoints, abs=1e-3)  # to float32 rounding of width - x
    assert twice.boxes == pytest.approx(p.boxes, abs=1e-3)


@pytest.mark.parametrize("rate", [15, 25, 60])
def test_resampling_keeps_the_duration_and_interpolates(rate):
    p = poses(90)
    kp = np.repeat(p.keypoints[:1], 90, axis=0)
    kp[..., 0] += 3.0 * p.frames[:, None]  # moving 3 px per source frame: linear, so interpolation is exact
    p = p._replace(keypoints=kp)
    out = run(f"fps_{rate}", p)
    assert out.frames[0] == 0 and np.all(np.diff(out.frames) == 1)
    assert out.frames[-1] / rate == pytest.approx(p.frames[-1] / 30.0, abs=1.0 / rate)  # the same seconds
    t = out.frames * 30.0 / rate
    on = np.isclose(t, np.round(t))
    assert np.array_equal(out.keypoints[on], p.keypoints[np.round(t[on]).astype(int)])  # source frames kept exactly
    moved = out.keypoints[:, J["nose"], 0] - kp[0, J["nose"], 0]
    assert moved == pytest.approx(3.0 * t, abs=1e-3)
    assert np.array_equal(out.scores, p.scores[np.floor(t + 0.5).astype(int)])  # the nearest frame's score


def test_resampling_does_not_bridge_a_gap():
    p = poses(40)
    keep = np.r_[0:10, 20:40]
    p = Poses(*(a[keep] for a in p))
    out = run("fps_60", p)
    source = out.frames / 2.0
    assert not ((source > 9) & (source < 20)).any()
    assert len(out.frames) == 19 + 39


@pytest.mark.parametrize("rate", [15, 25, 60])
def test_labels_follow_the_resampled_frames(rate):
    """Every relabelled frame has a resampled detection, and its label is its nearest source frame's."""
    t = make_track(50, walking=True)
    labels = {("clip", "3", int(f)): int(f >= 20) for f in t.frames}
    det = [Detection(int(f), b, k, 1.0, 3) for f, k, b in zip(t.frames, t.keypoints, t.boxes)]
    pert = PERTURBATIONS[f"fps_{rate}"]
    out = perturb_detections(det, pert, np.random.default_rng(0))
    new = relabelled(labels, pert)
    assert sorted(f for _, _, f in new) == [d.frame for d in out]
    for (_, _, n), y in new.items():
        assert y == int(np.floor(n * 30.0 / rate + 0.5) >= 20)


@pytest.mark.parametrize("height", [40, 500])
def test_pose_height_scales_the_whole_person_about_the_box_centre(height):
    p = poses(40, scale=120.0)
    out = run(f"height_{height}", p)
    h0, h1 = p.boxes[:, 3] - p.boxes[:, 1], out.boxes[:, 3] - out.boxes[:, 1]
    assert np.median(h1) == pytest.approx(height, rel=1e-4)
    s = height / np.median(h0)
    centre = lambda b: np.median((b[:, :2] + b[:, 2:]) / 2, axis=0)  # noqa: E731
    assert centre(out.boxes) == pytest.approx(centre(p.boxes), abs=1e-2)
    span = lambda kp: kp[:, J["nose"], :2] - kp[:, J["l_ankle"], :2]  # noqa: E731
    assert span(out.keypoints) == pytest.approx(s * span(p.keypoints), rel=1e-4, abs=1e-3)
    assert np.array_equal(out.keypoints[..., 2], p.keypoints[..., 2])


def test_detections_without_ids_are_perturbed_per_linked_person():
    tracks = people()  # two people, one with a gap
    det = [Detection(int(f), b, k, 1.0, None) for t in tracks.values()
           for f, k, b in zip(t.frames, t.keypoints, t.boxes)]
    out = perturb_detections(det, PERTURBATIONS["leg_missing"], np.random.default_rng(1))
    assert [d.frame for d in out] == [d.frame for d in det] and all(d.track_id is None for d in out)
    for t, start in zip(tracks.values(), (0, len(tracks[3]))):
        dropped = sum(bool((d.keypoints[:, 2] == 0).any()) for d in out[start:start + len(t)])
        assert 0 < dropped <= 30  # each person's own window, within their frames


def test_tracked_detections_keep_their_order_ids_and_scores():
    tracks = people()
    det = [Detection(int(f), b, k, 0.5 + tid, tid) for tid, t in tracks.items()
           for f, k, b in zip(t.frames, t.keypoints, t.boxes)]
    out = perturb_detections(det, PERTURBATIONS["hip_wide"], np.random.default_rng(0))
    assert [(d.frame, d.track_id, d.score) for d in out] == [(d.frame, d.track_id, d.score) for d in det]


def test_names_expand_sets_keep_order_and_name_unknown_ones():
    assert names(None) == [] and names("mirrored") == ["mirrored"]
    assert names("default") == SETS["default"] and "fps_15" not in names("default")
    assert names(["hip_narrow", "default"])[0] == "hip_narrow" and len(names(["hip_narrow", "default"])) == 14
    assert set(names("all")) == set(PERTURBATIONS)
    with pytest.raises(ValueError, match="unknown perturbation 'hips_narrow'"):
        names(["hips_narrow"])
