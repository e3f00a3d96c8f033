"""Linking detections without ids into tracks: generated walkers with gaps and crossings, and the
real OpenPose sample against JAAD's annotated pedestrians."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from pedstate.link_quality import compare, main, score_linking
from pedstate.tracks.detections import Detection
from pedstate.tracks.greedy_linking import link_greedy
from pedstate.tracks.linking import link_detections, oks
from tests.helpers.tracks import SHARED, make_track


def walker(who: int, x0: float, speed: float, frames, missing=(), seed: int = 0) -> list[Detection]:
    """Detections of one generated pedestrian moving ``speed`` px/frame; ``score`` carries who it is."""
    t = make_track(max(frames) + 1, walking=speed != 0, seed=seed, offset=(x0, 300.0))
    out = []
    for f in frames:
        if f in missing:
            continue
        kp = t.keypoints[f].copy()
        kp[:, 0] += speed * f
        box = t.boxes[f] + np.array([speed * f, 0, speed * f, 0], np.float32)
        out.append(Detection(f, box, kp, score=float(who)))
    return out


def scene() -> list[Detection]:
    frames = range(100)
    a = walker(0, 200.0, 6.0, frames, missing=set(range(45, 53)), seed=1)  # unseen for 8 frames while crossing b
    b = walker(1, 800.0, -6.0, frames, missing=set(range(20, 25)), seed=2)
    c = walker(2, 1500.0, 0.0, frames, missing={10, 30, 31, 70}, seed=3)  # standing, missed now and then
    noise = walker(3, 1100.0, 0.0, [60], seed=4)  # one false detection
    return a + b + c + noise


def owners(tracks) -> list[Counter]:
    """Per linked track, how many of its detections came from each generated pedestrian."""
    return [Counter(round(float(x)) for x in t.meta["who"]) for t in tracks]


def linked(link, dets, **kw):
    who = {(d.frame, float(d.box[0])): d.score for d in dets}
    tracks = link(dets, **kw)
    for t in tracks:
        t.meta["who"] = [who[(int(f), float(b[0]))] for f, b in zip(t.frames, t.boxes)]
    return tracks


def test_assignment_keeps_each_walker_one_track_through_gaps_and_crossings():
    dets = scene()
    tracks = linked(link_detections, dets)
    per_track = owners(tracks)
    assert all(len(c) == 1 for c in per_track), per_track  # no track jumps to another pedestrian
    n_dets = Counter(int(d.score) for d in dets)
    assert sorted(per_track, key=lambda c: min(c)) == [Counter({k: n}) for k, n in sorted(n_dets.items())]
    assert all(np.all(np.diff(t.frames) > 0) and (t.labels == -1).all() for t in tracks)


def test_greedy_linking_breaks_the_same_scene():
    tracks = linked(link_greedy, scene())
    fragments = Counter(k for c in owners(tracks) for k in c)
    assert fragments[0] >= 2 and fragments[1] >= 2 and fragments[2] >= 3  # every gap restarts a track


def test_max_gap_and_min_length():
    dets = scene()
    assert len(link_detections(dets, max_gap=4)) == len(link_detections(dets)) + 2  # a (8 frames unseen), b (5) split
    kept = link_detections(dets, min_length=2)
    assert len(kept) == 3 and min(len(t) for t in kept) > 1  # the one-frame false detection is dropped


def test_oks_is_one_for_the_same_pose_and_falls_with_distance_and_ignores_missing_joints():
    kp = make_track(1).keypoints.astype(np.float64)
    far, near = kp.copy(), kp.copy()
    far[..., 0] += 40.0
    near[..., 0] += 4.0
    near[0, :5] = 0.0  # the head missing in one pose: those joints do not count
    s = oks(kp, np.concatenate([kp, near, far]), np.array([170.0 * 50.0]))[0]
    assert s[0] == pytest.approx(1.0) and 1.0 > s[1] > s[2] > 0.0
    nothing = np.zeros_like(kp)
    assert np.isnan(oks(kp, nothing, np.array([1.0]))[0, 0])


def test_score_linking_counts_mixed_tracks_and_switches():
    from pedstate.tracks.track import Track

    box_a, box_b = np.array([0, 0, 10, 20.0]), np.array([100, 0, 110, 20.0])

    def tr(i, boxes):
        n = len(boxes)
        return Track("v", str(i), range(n), np.zeros((n, 17, 3)), boxes, -np.ones(n), np.ones(n, bool))

    ann = {"a": {f: box_a for f in range(4)}, "b": {f: box_b for f in range(4)}}
    jumped = tr(0, [box_a, box_a, box_b, box_b])  # follows a, then b
    other = tr(1, [box_b, box_b, box_a, box_a])
    s = score_linking([jumped, other], ann)
    assert (s["fragments_per_pedestrian"], s["identity_switches"], s["mixed_tracks"]) == (2.0, 2, 2)
    assert s["matched_detections"] == s["detections"] == 8 and s["unmatched_tracks"] == 0


@pytest.fixture
def openpose_sample():
    sample, annotations = SHARED / "JAAD_openpose_sample", SHARED / "JAAD" / "annotations"
    if not sample.is_dir() or not annotations.is_dir():
        pytest.skip("../shared/JAAD_openpose_sample or ../shared/JAAD is not present")
    return sample, annotations


def test_real_sample_far_fewer_fragments_than_greedy(openpose_sample, capsys):
    rows = {(r["linker"], r["video"]): r for r in compare(*openpose_sample)}
    before, after = rows["greedy", "all"], rows["assignment", "all"]
    assert before["matched_pedestrians"] == after["matched_pedestrians"] > 10  # the same people found
    assert after["linked_tracks"] <= 0.6 * before["linked_tracks"]
    assert after["fragments_per_pedestrian"] <= 0.7 * before["fragments_per_pedestrian"]
    assert after["identity_switches"] <= 0.6 * before["identity_switches"]
    assert rows["greedy", "video_0054"]["linked_tracks"] == 24 and rows["greedy", "video_0067"]["linked_tracks"] == 22
    assert main([str(openpose_sample[0]), "--annotations", str(openpose_sample[1])]) == 0
    table = capsys.readouterr().out
    assert table.startswith("| linking |") and table.count("\n| assignment |") == 4
