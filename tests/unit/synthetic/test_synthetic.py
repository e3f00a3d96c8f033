"""Tests of the embedded synthetic dataset generator (pedstate.synthetic)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from pedstate.synthetic import behaviour, dataset_stats, gait, generate, skeleton
from pedstate.synthetic.dataset import dataset_key, resolve_params
from pedstate.tracks.keypoints import J
from tests.helpers.cli import ROOT

ACTIONS = {"walking", "standing"}
GESTURES = {"__undefined__", "greet", "yield", "rightofway", "other"}


@pytest.fixture(scope="module")
def small(tmp_path_factory) -> Path:
    return generate(tmp_path_factory.mktemp("syn"), num_videos=6, seed=1, progress=False)


@pytest.fixture(scope="module")
def medium_stats(tmp_path_factory) -> dict:
    d = generate(tmp_path_factory.mktemp("syn_m"), num_videos=24, seed=0, progress=False)
    return dataset_stats(d)


def _files(d: Path) -> dict:
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


def test_layout(small):
    assert (small / "DONE").exists()
    names = [f"video_{i:04d}" for i in range(1, 7)]
    for n in names:
        assert (small / "annotations" / f"{n}.xml").exists()
        assert (small / "annotations_vehicle" / f"{n}_vehicle.xml").exists()
        assert (small / "poses" / "alphapose" / f"{n}.json").exists()
    for split in ("default", "high_visibility", "all_videos"):
        listed = []
        for part in ("train", "val", "test"):
            listed += (small / "split_ids" / split / f"{part}.txt").read_text().split()
        assert sorted(listed) == names


def test_determinism(tmp_path, small):
    again = generate(tmp_path, num_videos=6, seed=1, progress=False)
    assert again.name == small.name
    assert _files(again) == _files(small)


def test_worker_processes_write_the_same_files(tmp_path, small):
    parallel = generate(tmp_path, num_videos=6, seed=1, progress=False, workers=2)
    assert parallel.name == small.name
    assert _files(parallel) == _files(small)


def test_workers_that_cannot_start_leave_the_work_to_this_process(tmp_path, small):
    # spawned workers re-run a script that has no __main__ guard and die: the videos are still written
    script = tmp_path / "no_guard.py"
    script.write_text("import pedstate.synthetic.dataset as d\nd.start_method = lambda: 'spawn'\n"
                      f"d.generate({str(tmp_path / 'out')!r}, num_videos=6, seed=1, progress=False, workers=2)\n")
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "worker processes failed" in proc.stderr
    (out,) = (tmp_path / "out").iterdir()  # no temporary directory left beside it
    assert _files(out) == _files(small)


def test_cache_and_keys(tmp_path):
    d = generate(tmp_path, num_videos=2, seed=5, progress=False)
    stamp = {p: p.stat().st_mtime_ns for p in d.rglob("*")}
    assert generate(tmp_path, num_videos=2, seed=5, progress=False) == d
    assert {p: p.stat().st_mtime_ns for p in d.rglob("*")} == stamp
    assert not list(tmp_path.glob(".tmp-*"))
    other = generate(tmp_path, num_videos=2, seed=6, progress=False)
    assert other != d and (other / "DONE").exists()
    assert dataset_key(resolve_params(2, 5, {"noise_scale": 0.5})) != d.name
    assert dataset_key(resolve_params(2, 5, {"noise_scale": 1.0})) == d.name  # defaults are explicit
    with pytest.raises(TypeError):
        generate(tmp_path, num_videos=2, bogus=1)


def test_an_edit_to_the_generator_source_changes_the_key(tmp_path, monkeypatch):
    from pedstate.synthetic import dataset

    for name in ("synthetic/scene.py", "motion/bvh.py", "motion/library/README.md", "train.py"):
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text("x = 1\n")
    before = dataset.source_digest(tmp_path)
    (tmp_path / "train.py").write_text("x = 2\n")  # not the generator's
    (tmp_path / "motion/library/README.md").write_text("x = 2\n")  # not code
    assert dataset.source_digest.__wrapped__(tmp_path) == before
    (tmp_path / "synthetic/scene.py").write_text("x = 2\n")
    edited = dataset.source_digest.__wrapped__(tmp_path)
    (tmp_path / "motion/new.py").write_text("")
    assert len({before, edited, dataset.source_digest.__wrapped__(tmp_path)}) == 3
    plain = dataset_key(resolve_params(2, 5, {}))
    monkeypatch.setattr(dataset, "source_digest", lambda: edited)
    assert dataset_key(resolve_params(2, 5, {})) != plain


@pytest.mark.parametrize("damage", ["truncate", "edit", "delete", "no_done_manifest"])
def test_damaged_dataset_is_detected_and_rebuilt(tmp_path, damage):
    d = generate(tmp_path, num_videos=2, seed=5, progress=False)
    clean = _files(d)
    victim = d / "poses" / "alphapose" / "video_0001.json"
    if damage == "truncate":
        victim.write_bytes(victim.read_bytes()[: victim.stat().st_size // 2])
    elif damage == "edit":
        data = bytearray(victim.read_bytes())
        data[100] ^= 1
        victim.write_bytes(bytes(data))
    elif damage == "delete":
        victim.unlink()
    else:
        (d / "DONE").write_text("2\n")  # a marker that vouches for nothing
    assert generate(tmp_path, num_videos=2, seed=5, progress=False) == d
    assert _files(d) == clean


def test_a_copy_published_meanwhile_by_another_process_is_kept(tmp_path, monkeypatch):
    # Another job publishes the same dataset while this one generates: its copy may already be
    # read, so it must stay in place, untouched, and this job's own copy is dropped.
    from pedstate.synthetic import dataset

    write_splits, theirs = dataset.writer.write_splits, {}

    def publish_first(*args, **kwargs):
        monkeypatch.setattr(dataset.writer, "write_splits", write_splits)
        d = generate(tmp_path, num_videos=2, seed=5, progress=False)
        theirs.update(dir=d, inode=d.stat().st_ino, files=_files(d))
        write_splits(*args, **kwargs)

    monkeypatch.setattr(dataset.writer, "write_splits", publish_first)
    d = generate(tmp_path, num_videos=2, seed=5, progress=False)
    assert d == theirs["dir"] and d.stat().st_ino == theirs["inode"] and _files(d) == theirs["files"]
    assert not list(tmp_path.glob(".t*"))


def test_annotation_xml(small):
    root = ET.parse(small / "annotations" / "video_0001.xml").getroot()
    assert root.findtext("version") == "1.1"
    assert root.findtext("meta/task/name") == "video_0001"
    size = int(root.findtext("meta/task/size"))
    assert root.findtext("meta/task/original_size/width") == "1920"
    assert root.findtext("meta/task/original_size/height") == "1080"
    tracks = root.findall("track")
    assert any(t.get("label") == "pedestrian" for t in tracks)
    for t in tracks:
        assert t.get("label") in ("pedestrian", "ped")
        frames = []
        for b in t.findall("box"):
            attrs = {a.get("name"): a.text for a in b.findall("attribute")}
            frames.append(int(b.get("frame")))
            x0, y0, x1, y1 = (float(b.get(k)) for k in ("xtl", "ytl", "xbr", "ybr"))
            assert 0 <= x0 < x1 <= 1920 and 0 <= y0 < y1 <= 1080
            assert b.get("keyframe") == "1" and b.get("outside") == "0"
            assert attrs["occlusion"] in ("none", "part", "full")
            assert b.get("occluded") == str(int(attrs["occlusion"] != "none"))
            if t.get("label") == "pedestrian":
                assert attrs["id"].endswith("b")
                assert attrs["action"] in ACTIONS
                assert attrs["hand_gesture"] in GESTURES
                assert attrs["look"] in ("looking", "not-looking")
                assert attrs["cross"] in ("crossing", "not-crossing")
                assert {"old_id", "reaction", "nod"} <= set(attrs)
            else:
                assert "action" not in attrs and not attrs["id"].endswith("b")
        assert frames == sorted(frames) and len(set(frames)) == len(frames)
        assert 0 <= frames[0] and frames[-1] < size
    veh = ET.parse(small / "annotations_vehicle" / "video_0001_vehicle.xml").getroot()
    acts = [f.get("action") for f in veh.findall("frame")]
    assert len(acts) == size
    assert set(acts) <= {"stopped", "moving_slow", "moving_fast", "decelerating", "accelerating"}


def test_alphapose_json(small):
    dets = json.loads((small / "poses" / "alphapose" / "video_0001.json").read_text())
    assert dets
    for d in dets:
        assert set(d) == {"image_id", "category_id", "keypoints", "score", "box", "idx"}
        assert d["image_id"].endswith(".jpg") and d["image_id"][:-4].isdigit()
        assert d["category_id"] == 1 and isinstance(d["idx"], int)
        kp = np.asarray(d["keypoints"]).reshape(17, 3)
        assert ((kp[:, 2] >= 0) & (kp[:, 2] <= 1)).all()
        assert len(d["box"]) == 4 and d["box"][2] > 0 and d["box"][3] > 0
    scores = np.array([d["score"] for d in dets])
    assert (scores > 1).mean() > 0.9 and np.median(scores) > 2.2


def test_false_positives(small):
    fp = {}
    for f in sorted((small / "poses" / "alphapose").glob("*.json")):
        for d in json.loads(f.read_text()):
            if d["idx"] >= 1000:
                fp.setdefault((f.stem, d["idx"]), set()).add(tuple(d["box"]))
                assert d["score"] < 2.5
    assert fp and all(len(boxes) == 1 for boxes in fp.values())  # a static spurious object


def test_stats_like_jaad(medium_stats):
    s = medium_stats
    assert 0.75 <= s["walking_fraction"] <= 0.92
    assert 0.1 <= s["transition_track_fraction"] <= 0.4
    # a 24-video sample: the default 960 videos give p1 38 px, JAAD 37 (docs/synthetic.md)
    assert s["box_height_pct"]["p1"] < 60 and s["box_height_pct"]["p99"] > 400
    assert 20 <= s["box_height_pct"]["p1"] and s["box_height_pct"]["p99"] < 700
    assert s["track_length_pct"]["min"] >= 15 and s["short_track_fraction"] > 0.05
    assert s["track_length_pct"]["max"] > 200
    assert s["keypoints_inside_fraction"] > 0.97
    assert 0.02 < s["low_conf_joint_fraction"] < 0.4
    assert 0.8 < s["box_detection_rate"] < 1.0
    assert s["occlusion"]["part"] > 0.03 and 0.005 < s["occlusion"]["full"] < 0.15
    assert s["gesture_fraction"] > 0
    ego = s["ego_actions"]  # every JAAD action occurs; more steady driving than JAAD's 6% (docs/synthetic.md)
    assert all(v > 0.01 for v in ego.values()) and sum(ego.values()) == pytest.approx(1.0)
    assert ego["decelerating"] + ego["accelerating"] > 0.2


def test_one_default_size():
    from omegaconf import OmegaConf

    from pedstate.synthetic import NUM_VIDEOS

    assert OmegaConf.load(ROOT / "conf" / "data" / "default.yaml").num_videos == NUM_VIDEOS


def test_default_size_scale(medium_stats):
    # 24 videos here; the default's 960 hold 485,936 box frames, 506 a video (a sample varies more)
    per_video = medium_stats["frames"] / medium_stats["videos"]
    assert 350 <= per_video <= 700


def test_gait_cadence_and_stride():
    leg = 0.93  # adult hip height
    f = gait.stride_frequency(1.3, leg) * 2  # steps per second
    assert 1.8 <= f <= 2.1
    assert 1.2 <= gait.stride_length(1.3, leg) <= 1.5


def test_skeleton_is_upright_and_walks():
    from pedstate.synthetic.behaviour import simulate_person

    rng = np.random.default_rng(0)
    body = skeleton.Body.from_height(1.75)
    m = simulate_person(rng, 90, 30.0, body, 1.3, 0.0, (0.0, 5.0), "walk")
    z = m["coco"][..., 2]
    assert (z[:, J["nose"]] > z[:, J["l_shoulder"]]).all()
    assert (z[:, J["l_hip"]] > z[:, J["l_knee"]]).all() and (z[:, J["r_knee"]] > z[:, J["r_ankle"]]).all()
    assert abs(z[:, J["nose"]].mean() - 0.93 * 1.75) < 0.1
    assert m["extra"][:, 1:5, 2].min(axis=1).max() < 1e-6  # a foot touches the ground
    travel = m["coco"][-1, J["l_hip"], 0] - m["coco"][0, J["l_hip"], 0]
    assert 3.2 < travel < 4.6  # 1.3 m/s for 3 s, along heading 0 (+x)
    # counter-phase arm swing: right arm forward when the right leg is back
    x = m["coco"][..., 0]
    leg = x[:, J["r_ankle"]] - x[:, J["l_ankle"]]
    arm = x[:, J["r_wrist"]] - x[:, J["l_wrist"]]
    if np.std(arm) > 0.02:  # not a walker with busy hands
        assert np.corrcoef(leg, arm)[0, 1] < -0.3
    s = simulate_person(rng, 90, 30.0, body, 1.3, 0.0, (0.0, 5.0), "stand")
    assert np.ptp(s["coco"][:, J["l_ankle"], 0]) < 0.3 and (s["label"] == 0).all()


def test_body_proportions_vary_as_documented():
    rng = np.random.default_rng(0)
    bodies = [skeleton.Body.sample(rng, 1.75) for _ in range(400)]
    sh = np.array([b.shoulder_width for b in bodies]) / 1.75
    hip = np.array([b.hip_width for b in bodies]) / 1.75
    assert 0.115 < sh.min() < 0.13 and 0.23 < sh.max() < 0.245  # 0.12-0.24 of stature
    assert 0.09 <= hip.min() < 0.1 and 0.14 < hip.max() <= 0.15
    assert abs(np.corrcoef(sh, hip)[0, 1]) < 0.15  # shoulders and hips vary on their own
    ref = skeleton.Body.from_height(1.75)
    for b in bodies:  # the eye line stays where stature puts it: torso and neck trade length
        assert b.torso + b.neck == pytest.approx(ref.torso + ref.neck)
        assert b.thigh + b.shank == pytest.approx(ref.thigh + ref.shank)
        assert 0.46 <= b.thigh / (b.thigh + b.shank) <= 0.54


def feet_apart(m: dict) -> np.ndarray:
    """Per frame, the ankles' distance across the body (perpendicular to its facing), metres."""
    fwd = m["body_fwd"][:, :2] / np.linalg.norm(m["body_fwd"][:, :2], axis=1, keepdims=True)
    across = np.stack([-fwd[:, 1], fwd[:, 0]], 1)
    d = m["coco"][:, J["l_ankle"], :2] - m["coco"][:, J["r_ankle"], :2]
    return np.abs((d * across).sum(1))


def feet_apart_by_class(step_width: str) -> tuple[np.ndarray, np.ndarray]:
    """Per person, the median ankle spacing walking and standing (the same 40 bodies)."""
    walk, stand = [], []
    for i in range(40):
        rng = np.random.default_rng(i)
        body = skeleton.Body.sample(rng, float(rng.uniform(1.55, 1.9)))
        for kind, out in (("walk", walk), ("stand", stand)):
            m = behaviour.simulate_person(np.random.default_rng(100 + i), 90, 30.0, body, 1.3, 0.0, (0.0, 0.0), kind,
                                          step_width=step_width)
            out.append(np.median(feet_apart(m)))
    return np.array(walk), np.array(stand)


def test_walkers_set_their_feet_one_step_width_apart_and_standers_anywhere_from_together_to_wide():
    """Walking, the feet land near the midline (step width ~0.08-0.12 m, behaviour.step_width_adduction);
    standing, anywhere from together to wide (standing.stance_abduction): how far apart the feet
    are head-on or from behind does not tell the two apart on its own."""
    walk, stand = feet_apart_by_class("narrow")
    assert 0.05 < np.median(walk) < 0.11 and walk.min() > 0.02 and walk.max() < 0.16
    assert stand.min() < np.median(walk) and stand.max() > 0.28  # closer together than a walker, or far wider
    assert 0.13 < np.median(stand) < 0.22 and np.mean(stand < walk.max()) > 0.2


def test_drawn_step_width_spaces_walkers_feet_as_standers_are():
    """``step_width="drawn"``: walkers' feet are spaced as standers' are, together to wide, so the
    spacing carries no class; the standers are the same people as with the narrow default."""
    walk, stand = feet_apart_by_class("drawn")
    for x in (walk, stand):
        assert x.min() < 0.07 and x.max() > 0.24 and 0.1 < np.median(x) < 0.2
    assert abs(np.median(walk) - np.median(stand)) < 0.06
    np.testing.assert_array_equal(stand, feet_apart_by_class("narrow")[1])


def test_plot_samples(tmp_path):
    pytest.importorskip("matplotlib")
    from pedstate.synthetic import plot_samples

    out = plot_samples(tmp_path / "fig.png")
    assert out.exists() and out.stat().st_size > 10_000


def _reference_dynamics(track, lo, hi, state):
    """Frame by frame, the definition in pedstate.compare."""
    rows = []
    b, lab, fr = track.boxes.astype(float), track.labels, track.frames
    for i in range(2, len(b)):
        if not (lab[i] == lab[i - 1] == lab[i - 2] == state and fr[i] - fr[i - 2] == 2):
            continue
        w = [max(b[j, 2] - b[j, 0], 1.0) for j in (i - 2, i - 1, i)]
        h = [max(b[j, 3] - b[j, 1], 1.0) for j in (i - 2, i - 1, i)]
        cx = [(b[j, 0] + b[j, 2]) / 2 for j in (i - 2, i - 1, i)]
        if lo <= h[2] < hi:
            rows.append([abs(np.log(w[2] / w[1])), abs(np.log(h[2] / h[1])), abs(cx[2] - cx[1]) / h[2],
                         abs(cx[2] - 2 * cx[1] + cx[0]) / h[2]])
    return np.array(rows)


@pytest.mark.parametrize("case", ["walking", "mixed labels", "frame gap"])
def test_box_dynamics_matches_a_frame_by_frame_reference(case):
    from pedstate.compare import MEASURES, box_dynamics
    from pedstate.tracks.track import Track

    rng = np.random.default_rng(len(case))
    T = 40
    frames = np.arange(T) + (np.arange(T) >= 20) * 5 * (case == "frame gap")
    labels = np.ones(T, np.int8) if case != "mixed labels" else (rng.random(T) < 0.6).astype(np.int8)
    x0, h = np.cumsum(rng.normal(2, 3, T)) + 500, 100 + 60 * rng.random(T)
    boxes = np.column_stack([x0, 300 - h, x0 + h * rng.uniform(0.3, 0.5, T), np.full(T, 300.0)])
    track = Track("v", "p", frames, np.zeros((T, 17, 3)), boxes, labels, np.zeros(T, bool))
    got = box_dynamics([track], bands=((0, 130), (130, 200)))
    for state, code in (("walking", 1), ("standing", 0)):
        for lo, hi in ((0, 130), (130, 200)):
            ref, row = _reference_dynamics(track, lo, hi, code), got[state][f"{lo}-{hi} px"]
            assert row["frames"] == len(ref)
            if len(ref):
                np.testing.assert_allclose([row[k] for k in MEASURES], ref.mean(0), rtol=1e-4)
            else:
                assert all(np.isnan(row[k]) for k in MEASURES)


@pytest.mark.slow  # the command, in a subprocess
def test_cli_compares_box_dynamics_with_a_jaad_tree(tmp_path, small):
    # any JAAD-shaped tree will do; the generated one stands in for a JAAD checkout here
    proc = subprocess.run([sys.executable, "-m", "pedstate.compare", str(small), "--generated", str(small),
                           "--jaad-split", "default"],
                          cwd=ROOT, capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PEDSTATE_CACHE": str(tmp_path), "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr[-2000:]
    table = proc.stdout.split("box dynamics")[1].splitlines()
    ratios = [float(line.split()[-1]) for line in table if line.strip().startswith("|d log w|")]
    assert len(ratios) == 6 and all(np.isfinite(r) and r > 0 for r in ratios)
    assert f"generated: {small}" in proc.stdout


@pytest.mark.parametrize("k", [1, 2, 5, 6])
@pytest.mark.parametrize("T", [1, 3, 40])
def test_running_mean_matches_a_convolution(k, T):
    from pedstate.synthetic.annotator import running_mean

    x = np.random.default_rng(T * 10 + k).normal(size=(T, 4))
    pad = np.pad(x, ((k // 2, k - 1 - k // 2), (0, 0)), mode="edge")
    ref = np.column_stack([np.convolve(pad[:, j], np.ones(k) / k, mode="valid") for j in range(4)])
    np.testing.assert_allclose(running_mean(x, k), ref, atol=1e-12)


def test_annotated_box_moves_as_a_whole_by_the_stated_amount():
    from pedstate.synthetic import annotator as A

    T = 20_000
    h = np.linspace(40, 500, T)
    extent = np.column_stack([np.full(T, 800.0), 900 - h, 800 + 0.4 * h, np.full(T, 900.0)])
    box = A.annotate(np.random.default_rng(0), extent)
    smooth = A.running_mean(extent, A.SMOOTH_FRAMES)
    np.testing.assert_allclose(box[:, 2] - box[:, 0], smooth[:, 2] - smooth[:, 0], atol=1e-9)  # width kept
    np.testing.assert_allclose(box[:, [1, 3]], smooth[:, [1, 3]])  # no vertical shift
    z = (box[:, 0] - smooth[:, 0]) / (A.SHIFT_SCALE * (A.SHIFT_PX + A.SHIFT_PER_HEIGHT * h))
    assert abs(z.std() - 1) < 0.03 and abs(z.mean()) < 0.03


def test_the_annotator_changes_the_boxes_and_nothing_the_pose_estimator_sees(tmp_path, small, monkeypatch):
    from pedstate.synthetic import annotator

    monkeypatch.setattr(annotator, "annotate", lambda rng, extent: extent.copy())  # the tight box as before
    plain = generate(tmp_path, num_videos=6, seed=1, progress=False, workers=1)
    assert plain.name == small.name  # same parameters, same key: compare file by file
    ours, theirs = _files(small), _files(plain)
    poses = [k for k in ours if k.startswith("poses/")]
    assert poses and all(ours[k] == theirs[k] for k in poses)
    assert any(ours[k] != theirs[k] for k in ours if k.startswith("annotations/"))


def test_one_walker_in_four_strolls():
    from pedstate.synthetic.scene import walking_speed

    rng = np.random.default_rng(0)
    v = np.array([walking_speed(rng) for _ in range(4000)])
    assert 0.5 <= v.min() and v.max() <= 1.8
    assert 0.22 < np.mean(v < 0.9) < 0.28 and 1.3 < np.median(v[v >= 0.8]) < 1.4
