"""``pedstate.view``'s inputs: predict's tracks and CSV, the labels, and a clear error for each
mistake, naming the file and the entry."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf
from PIL import Image

from pedstate.errors import InputError
from pedstate.prediction.stream import predict_files
from pedstate.view.__main__ import view
from pedstate.view.render import STANDING_RGB, WALKING_RGB, ClipRenderer
from tests.helpers.checkpoints import CONFIGS, save_checkpoint
from tests.helpers.files import config as predict_config
from tests.helpers.files import people, read_csv, write_alphapose

ROOT = Path(__file__).resolve().parents[3]


def config(**kw):
    base = OmegaConf.load(ROOT / "conf" / "view.yaml")
    base.pop("hydra")
    return OmegaConf.merge(base, {"backend": "numpy", **kw})


@pytest.fixture(scope="module")
def clip(tmp_path_factory):
    """Two people in one AlphaPose file, predict's CSV of them with a small checkpoint, labels."""
    d = tmp_path_factory.mktemp("clip")
    ckpt = save_checkpoint(d / "last.ckpt", CONFIGS["pose_box"])
    poses = write_alphapose(d / "walk.json", people())
    preds = d / "preds.csv"
    predict_files(predict_config(ckpt, poses, preds, backend="numpy"))
    labels = d / "labels.csv"
    with open(labels, "w", newline="") as f:
        csv.writer(f).writerows([("clip", "track", "frame", "action"), *[("walk", 3, k, "walking") for k in range(40)]])
    return ckpt, poses, preds, labels


def test_sheet_from_predict_csv_equals_the_sheet_predicted_here_and_has_each_state_colour(clip, tmp_path):
    ckpt, poses, preds, labels = clip
    a, b = tmp_path / "a.png", tmp_path / "b.png"
    assert view(config(input=str(poses), predictions=str(preds), labels=str(labels), output=None, sheet=str(a),
                       crop=False)) == [a]
    still = tmp_path / "still.png"
    assert view(config(input=str(poses), ckpt_path=str(ckpt), labels=str(labels), output=str(still), still=20,
                       sheet=str(b), crop=False)) == [still, b]
    img = np.asarray(Image.open(a).convert("RGB"))
    assert np.array_equal(img, np.asarray(Image.open(b).convert("RGB")))  # the same predictions as predict's
    _, rows = read_csv(preds)
    state = {(r["track"], int(r["frame"])): r["state"] for r in rows}
    tiles = ClipRenderer([], (1920, 1080), 480, crop=False)  # the sheet's tiles: half of width=960, whole canvas
    track = people()[3]
    x, y = tiles.to_pixels(track.keypoints[0, 11, :2])
    expected = WALKING_RGB if state[("3", 0)] == "walking" else STANDING_RGB
    assert tuple(int(v) for v in img[22 + y, x]) == expected  # the first tile is frame 0, under the header
    frame = np.asarray(Image.open(still).convert("RGB"))
    x, y = ClipRenderer([], (1920, 1080), 960, crop=False).to_pixels(track.keypoints[20, 11, :2])
    assert tuple(int(v) for v in frame[y, x]) == (WALKING_RGB if state[("3", 20)] == "walking" else STANDING_RGB)


def test_mistakes_name_the_file_and_entry(clip, tmp_path):
    ckpt, poses, preds, labels = clip
    with pytest.raises(InputError, match=r"clip: the input holds 2 clips"):
        write_alphapose(tmp_path / "other.json", people())
        write_alphapose(tmp_path / "walk.json", people())
        view(config(input=str(tmp_path), output=None, sheet=str(tmp_path / "s.png")))
    with pytest.raises(InputError, match=r"clip: no clip 'nope'"):
        view(config(input=str(poses), clip="nope", output=None, sheet=str(tmp_path / "s.png")))
    bad = tmp_path / "bad.csv"
    bad.write_text("clip,track,frame,p_walking,state\nwalk,3,0,0.5,walking\nwalk,3,1,high,walking\n")
    with pytest.raises(InputError, match=r"bad.csv: line 3: frame '1' / p_walking 'high'"):
        view(config(input=str(poses), predictions=str(bad), output=None, sheet=str(tmp_path / "s.png")))
    with pytest.raises(InputError, match=r"clip: no row of clip 'walk'"):
        bad.write_text("clip,track,frame,p_walking,state\nother,3,0,0.5,walking\n")
        view(config(input=str(poses), predictions=str(bad), output=None, sheet=str(tmp_path / "s.png")))
    with pytest.raises(InputError, match=r"output: nothing to write"):
        view(config(input=str(poses), output=None, sheet=None))
    with pytest.raises(InputError, match=r"output: unknown video format '.avi'"):
        view(config(input=str(poses), predictions=str(preds), output=str(tmp_path / "v.avi"), sheet=None))
    with pytest.raises(InputError, match=r"video: not found"):
        view(config(input=str(poses), video=str(tmp_path / "none.mp4"), output=None, sheet=str(tmp_path / "s.png")))
    assert not list(tmp_path.glob("*.png")) and not list(tmp_path.glob(".*"))
