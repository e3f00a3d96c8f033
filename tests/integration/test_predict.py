"""`python -m pedstate.predict` on pose-estimator files written here, against the batch model."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from pedstate.features import extract
from pedstate.model.checkpoint import load_checkpoint
from pedstate.prediction.stream import HEADER, predict_files
from pedstate.tracks.openpose import BODY_25
from pedstate.tracks.track import Track
from tests.helpers.checkpoints import CONFIGS, save_checkpoint
from tests.helpers.cli import run_cli
from tests.helpers.files import config, people, read_csv, write_alphapose
from tests.helpers.tracks import SHARED, make_track


@pytest.fixture(scope="module")
def ckpt(tmp_path_factory) -> Path:
    return save_checkpoint(tmp_path_factory.mktemp("ckpt") / "last.ckpt", CONFIGS["pose_box"])








def batch_p(ckpt: Path, track: Track) -> np.ndarray:
    net, cfg, _ = load_checkpoint(ckpt)
    feats = {g: torch.from_numpy(x)[None] for g, x in extract(track, cfg).items()}
    with torch.no_grad():
        return net(feats, torch.ones(1, len(track), dtype=torch.bool))[0].softmax(-1)[0, :, 1].numpy()


def test_cli_directory_of_alphapose_files(ckpt, tmp_path):
    poses = tmp_path / "poses"
    poses.mkdir()
    tracks = people()
    write_alphapose(poses / "clip_ids.json", tracks)
    write_alphapose(poses / "clip_noids.json", {0: tracks[3]}, with_ids=False)  # linked by box overlap
    out = tmp_path / "preds.csv"
    run_cli("pedstate.predict", f"ckpt_path={ckpt}", f"input={poses}", f"output={out}",
            f"hydra.run.dir={tmp_path / 'run'}", cache=tmp_path / "cache")
    header, rows = read_csv(out)
    assert header == HEADER == ["clip", "track", "frame", "p_walking", "state"]
    assert {r["clip"] for r in rows} == {"clip_ids", "clip_noids"}
    for clip, tid, tr in [("clip_ids", "3", tracks[3]), ("clip_ids", "8", tracks[8]), ("clip_noids", "0", tracks[3])]:
        mine = [r for r in rows if r["clip"] == clip and r["track"] == tid]
        assert [int(r["frame"]) for r in mine] == tr.frames.tolist()
        p = np.array([float(r["p_walking"]) for r in mine])
        np.testing.assert_allclose(p, batch_p(ckpt, tr), atol=2e-6)  # 6 decimals in the file
        assert [r["state"] for r in mine] == ["walking" if q >= 0.5 else "standing" for q in p]
    assert len(rows) == 2 * 40 + len(tracks[8])


def write_openpose(directory: Path, tracks: dict) -> Path:
    """BODY_25 per-frame files, as OpenPose --write_json writes them (no person ids)."""
    directory.mkdir(parents=True)
    frames = sorted({int(f) for tr in tracks.values() for f in tr.frames})
    for f in frames:
        people = []
        for tr in tracks.values():
            hit = np.flatnonzero(tr.frames == f)
            if len(hit):
                body = np.zeros((25, 3), np.float32)
                body[BODY_25] = tr.keypoints[hit[0]]
                people.append({"person_id": [-1], "pose_keypoints_2d": body.ravel().tolist()})
        (directory / f"clip_{f:012d}_keypoints.json").write_text(json.dumps({"version": 1.3, "people": people}))
    return directory




@pytest.mark.parametrize("backend", ["numpy", "onnx"])
def test_openpose_directory_is_one_linked_clip(ckpt, tmp_path, backend):
    tracks = {0: make_track(30, seed=4)}
    src = write_openpose(tmp_path / "video_0001", tracks)
    out = tmp_path / "preds.csv"
    assert predict_files(config(ckpt, src, out, backend=backend)) == 30
    _, rows = read_csv(out)
    assert {r["clip"] for r in rows} == {"video_0001"} and {r["track"] for r in rows} == {"0"}
    # OpenPose gives no box: the reader's box spans the joints, which is what the batch model sees too.
    from pedstate.tracks.openpose import read_openpose

    dets = read_openpose(src)
    tr = Track("v", "0", [d.frame for d in dets], np.stack([d.keypoints for d in dets]),
               np.stack([d.box for d in dets]), np.zeros(30), np.ones(30, bool))
    np.testing.assert_allclose([float(r["p_walking"]) for r in rows], batch_p(ckpt, tr), atol=2e-6)


def test_hysteresis_sets_the_state_column(ckpt, tmp_path):
    from pedstate.online.hysteresis import Hysteresis

    src = write_alphapose(tmp_path / "clip.json", people())
    out = tmp_path / "preds.csv"
    predict_files(config(ckpt, src, out, backend="numpy", hysteresis={"enter": 0.6, "leave": 0.4}))
    _, rows = read_csv(out)
    for tid in ("3", "8"):
        mine = [r for r in rows if r["track"] == tid]
        p = np.array([float(r["p_walking"]) for r in mine])
        expected = Hysteresis(0.6, 0.4).track(p)
        assert [r["state"] for r in mine] == ["walking" if w else "standing" for w in expected]


def test_real_openpose_sample(ckpt, tmp_path):
    sample = SHARED / "JAAD_openpose_sample"
    if not sample.is_dir():
        pytest.skip("../shared/JAAD_openpose_sample is not present")
    out = tmp_path / "preds.csv"
    n = predict_files(config(ckpt, sample, out))
    _, rows = read_csv(out)
    assert n == len(rows) > 0
    assert {r["clip"] for r in rows} <= {p.name for p in sample.iterdir() if p.is_dir()}
    assert all(0.0 <= float(r["p_walking"]) <= 1.0 for r in rows)


def test_link_quality_labels_name_predicts_own_rows_on_the_real_sample(ckpt, tmp_path, capsys):
    from pedstate.link_quality import main as link_quality

    sample, annotations = SHARED / "JAAD_openpose_sample", SHARED / "JAAD" / "annotations"
    if not (sample.is_dir() and annotations.is_dir()):
        pytest.skip("../shared/JAAD_openpose_sample or ../shared/JAAD is not present")
    predict_files(config(ckpt, sample, tmp_path / "preds.csv"))
    assert link_quality([str(sample), "--annotations", str(annotations), "--labels", str(tmp_path / "l.csv")]) == 0
    predicted = {(r["clip"], r["track"], r["frame"]) for r in read_csv(tmp_path / "preds.csv")[1]}
    header, labels = read_csv(tmp_path / "l.csv")
    assert header == ["clip", "track", "frame", "action"] and len(labels) > 100
    assert {(r["clip"], r["track"], r["frame"]) for r in labels} <= predicted  # predict's tracks, by name
    assert {r["action"] for r in labels} == {"walking"}  # the sample's annotated pedestrians walk
    assert len({(r["clip"], r["track"]) for r in labels}) < len({k[:2] for k in predicted})  # not every track


def test_missing_input_is_named(ckpt, tmp_path):
    proc = run_cli("pedstate.predict", f"ckpt_path={ckpt}", f"input={tmp_path / 'nope.json'}",
                   f"output={tmp_path / 'p.csv'}", f"hydra.run.dir={tmp_path / 'run'}", cache=tmp_path, check=False)
    assert proc.returncode == 2 and "nope.json: input: not found" in proc.stderr
