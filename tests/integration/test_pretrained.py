"""The shipped model: rebuilt by one command, reproducibly, and used where no checkpoint is given."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pedstate.locations import PRETRAINED_FILES, pretrained_checkpoint, pretrained_files
from pedstate.online import OnlineEstimator
from tests.helpers.cli import TINY, run_cli
from tests.helpers.files import people, read_csv, write_alphapose


def test_rebuilding_twice_gives_the_same_model(tmp_path):
    outs = [tmp_path / "a", tmp_path / "b"]
    for out in outs:
        run_cli("pedstate.pretrained", "--output", str(out), *TINY, cache=tmp_path / "cache")
    for out in outs:
        assert sorted(p.name for p in pretrained_files(out)) == sorted(PRETRAINED_FILES)
    a, b = (np.load(out / "model.npz") for out in outs)
    assert set(a.files) == set(b.files) and all(np.array_equal(a[k], b[k]) for k in a.files)
    ma, mb = (json.loads((out / "metrics.json").read_text()) for out in outs)
    assert ma["test"] == mb["test"] and "trained_by" in ma
    assert json.loads((outs[0] / "model.json").read_text())["checkpoint"] == "model.ckpt"


def test_predict_without_ckpt_path_uses_the_shipped_model(tmp_path):
    clip = write_alphapose(tmp_path / "clip.json", people())
    run_cli("pedstate.predict", f"input={clip}", f"output={tmp_path / 'shipped.csv'}", cache=tmp_path / "c")
    run_cli("pedstate.predict", f"input={clip}", f"output={tmp_path / 'torch.csv'}",
            f"ckpt_path={pretrained_checkpoint()}", "backend=torch", cache=tmp_path / "c")
    head, shipped = read_csv(tmp_path / "shipped.csv")
    _, ref = read_csv(tmp_path / "torch.csv")
    assert len(shipped) == len(ref) == sum(len(t) for t in people().values())
    np.testing.assert_allclose([float(r["p_walking"]) for r in shipped], [float(r["p_walking"]) for r in ref],
                               atol=1e-5)


def test_export_without_ckpt_path_exports_the_shipped_model(tmp_path):
    out = tmp_path / "model.onnx"
    run_cli("pedstate.export", f"output={out}", f"hydra.run.dir={tmp_path / 'run'}", cache=tmp_path / "c")
    ours, shipped = np.load(out.with_suffix(".npz")), np.load(pretrained_files()[2])
    assert set(ours.files) == set(shipped.files) and all(np.array_equal(ours[k], shipped[k]) for k in ours.files)


@pytest.mark.parametrize("backend", ["numpy", "onnx"])
def test_from_pretrained_runs_the_shipped_export(backend):
    est = OnlineEstimator.from_pretrained(backend=backend)
    track = people()[3]
    p = [est.update_arrays(int(f), np.array([0]), kp[None], box[None])[0]
         for f, kp, box in zip(track.frames, track.keypoints, track.boxes)]
    assert np.isfinite(p).all() and 0 <= min(p) and max(p) <= 1
