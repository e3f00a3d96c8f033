"""``data.pose_format=coco`` through training and ``pedstate.predict``: the generated data's poses
rewritten as COCO keypoint results (no track ids) train and score as their AlphaPose originals."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from pedstate.synthetic import generate
from tests.helpers.cli import TINY, run_cli

RUN = [o for o in TINY if not o.startswith("data.")]  # data=jaad: the tree below


@pytest.fixture(scope="module")
def cache(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("cache")


@pytest.fixture(scope="module")
def tree(cache, tmp_path_factory) -> tuple[Path, Path]:
    """(the generated JAAD tree, a directory of its poses as COCO results, one file per video)."""
    root = generate(cache / "synthetic", num_videos=10, seed=0, progress=False)
    coco = tmp_path_factory.mktemp("coco")
    for path in sorted((root / "poses" / "alphapose").glob("*.json")):
        coco_results = [{"image_id": int(d["image_id"].removesuffix(".jpg")), "category_id": 1,
                         "keypoints": d["keypoints"], "score": d["score"], "bbox": d["box"]}  # both x, y, w, h
                        for d in json.loads(path.read_text())]
        (coco / path.name).write_text(json.dumps(coco_results))
    return root, coco


@pytest.fixture(scope="module")
def coco_run(cache, tree, tmp_path_factory) -> Path:
    root, coco = tree
    run = tmp_path_factory.mktemp("coco_run")
    run_cli("pedstate.train", *RUN, "data=jaad", f"data.root={root}", f"data.poses={coco}", "data.pose_format=coco",
            f"hydra.run.dir={run}", cache=cache)
    return run


def test_coco_poses_train_as_their_alphapose_originals(cache, tree, coco_run, tmp_path):
    """Poses attach to the annotated tracks by box overlap whatever the format: the same features,
    so the same metrics, frame for frame."""
    root, _ = tree
    run_cli("pedstate.train", *RUN, "data=jaad", f"data.root={root}", f"data.poses={root / 'poses' / 'alphapose'}",
            "data.pose_format=alphapose", f"hydra.run.dir={tmp_path}", cache=cache)
    coco, alphapose = (json.loads((r / "metrics.json").read_text()) for r in (coco_run, tmp_path))
    assert coco["test"]["frames"] > 0 and coco["test"] == alphapose["test"]
    assert "poses (coco)" in (coco_run / "train.log").read_text()


def test_predict_reads_coco_results(cache, tree, coco_run, tmp_path):
    _, coco = tree
    clip = sorted(coco.glob("*.json"))[0]
    detections = json.loads(clip.read_text())
    best = json.loads((coco_run / "metrics.json").read_text())["best_checkpoint"]
    out = tmp_path / "preds.csv"
    run_cli("pedstate.predict", f"ckpt_path={best}", f"input={clip}", "format=coco", f"output={out}",
            f"hydra.run.dir={tmp_path / 'predict_run'}", cache=cache)  # its log too, not under outputs/
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == len(detections)  # every detection, linked into a track, scored once
    assert {int(r["frame"]) for r in rows} == {d["image_id"] for d in detections}
    assert len({r["track"] for r in rows}) > 1
    assert all(0.0 <= float(r["p_walking"]) <= 1.0 for r in rows)
    assert {r["state"] for r in rows} <= {"walking", "standing"}
