"""`python -m pedstate.view` with the shipped model on a realdev clip and on the OpenPose sample,
and `python -m pedstate.evaluate worst_clips=N`: sheets in the run directory and in TensorBoard."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from pedstate.evaluation.files import evaluate_files
from pedstate.view import video as vio
from pedstate.view.render import NO_PREDICTION_RGB, STANDING_RGB, WALKING_RGB
from tests.helpers.cli import run_cli
from tests.helpers.tracks import SHARED
from tests.integration.test_evaluate_files import ckpt, config, labelled  # noqa: F401 (fixtures)

REALDEV, OPENPOSE = SHARED / "realdev", SHARED / "JAAD_openpose_sample"
STATES = {WALKING_RGB, STANDING_RGB, NO_PREDICTION_RGB}


def state_pixels(img: np.ndarray, tol: int = 30) -> dict:
    """How many pixels are near each state colour (H.264 moves colours a little)."""
    img = img.astype(int)
    return {c: int((np.abs(img - np.array(c)).max(-1) <= tol).sum()) for c in STATES}


@pytest.mark.skipif(not (REALDEV / "labels.csv").is_file(), reason="../shared/realdev not present")
def test_realdev_clip_with_the_shipped_model(tmp_path):
    clip = "cmu_06_01_c00_side_r"  # a walker seen from the side: the shipped model calls it walking
    out = tmp_path / "clip.mp4"
    run_cli("pedstate.view", f"input={REALDEV / 'clips'}", f"clip={clip}", f"labels={REALDEV / 'labels.csv'}",
            f"output={out}", "backend=numpy", f"hydra.run.dir={tmp_path / 'run'}", cache=tmp_path / "cache")
    (w, h), frames = vio.open_frames(out)
    images = list(frames)
    assert len(images) == 121 and w == 960
    late = state_pixels(images[100])
    assert late[WALKING_RGB] > 200 and late[STANDING_RGB] < late[WALKING_RGB] / 10  # the skeleton and curve
    sheet = np.asarray(Image.open(out.with_name("clip_sheet.png")).convert("RGB"))
    assert state_pixels(sheet, 0)[WALKING_RGB] > 1000


@pytest.mark.skipif(not OPENPOSE.is_dir(), reason="../shared/JAAD_openpose_sample not present")
def test_openpose_sample_with_the_shipped_model(tmp_path):
    out = tmp_path / "op.gif"
    run_cli("pedstate.view", f"input={OPENPOSE / 'video_0054'}", f"output={out}", "backend=numpy", "width=480",
            f"hydra.run.dir={tmp_path / 'run'}", cache=tmp_path / "cache")
    with Image.open(out) as im:
        assert im.n_frames == 304 - 193 + 1  # every frame from the first detection to the last
        im.seek(40)
        counts = state_pixels(np.asarray(im.convert("RGB")), 4)
    assert counts[WALKING_RGB] > 50 and counts[STANDING_RGB] > 50  # both states among its linked tracks


def test_evaluate_writes_the_worst_clips_to_the_run_and_tensorboard(ckpt, labelled, tmp_path):  # noqa: F811
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    poses, labels = labelled
    out = tmp_path / "ev"
    evaluate_files(config(ckpt, poses, labels, out, plots=True, worst_clips=2))
    m = json.loads((out / "metrics.json").read_text())
    worst = m["worst_clips"]
    assert [w["rank"] for w in worst] == [1, 2] and worst[0]["error"] >= worst[1]["error"]
    names = sorted(p.name for p in (out / "worst_clips").iterdir())
    assert names == sorted(Path(w["files"][0]).name for w in worst)
    sheet = np.asarray(Image.open(out / "worst_clips" / names[0]).convert("RGB"))
    assert sum(state_pixels(sheet, 0)[c] for c in (WALKING_RGB, STANDING_RGB)) > 500
    tags = set()
    for events in (out / "tensorboard").glob("events.out.tfevents.*"):
        tags |= set(EventAccumulator(str(events)).Reload().Tags()["images"])
    assert {f"worst_clips/{Path(n).stem}" for n in names} <= tags
