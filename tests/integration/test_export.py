"""`python -m pedstate.export`: the ONNX model, its JSON and NumPy weights, run without torch."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pedstate.errors import InputError
from pedstate.online import OnlineEstimator
from pedstate.online.export import export
from tests.helpers.checkpoints import CONFIGS, save_checkpoint
from tests.helpers.cli import ROOT, run_cli
from tests.helpers.tracks import make_track

# Runs in a fresh interpreter where `import torch` fails: the exported model must not need it.
NO_TORCH = """
import json, sys
sys.modules["torch"] = None
import numpy as np
from pedstate.online.export import export
from pedstate.online import OnlineEstimator
from pedstate.errors import InputError
data = np.load(sys.argv[2])
out = {}
for backend in ("onnx", "numpy"):
    est = OnlineEstimator.from_export(sys.argv[1], backend=backend)
    out[backend] = [est.update_arrays(f, data["ids"], data["kp"][:, f], data["boxes"][:, f]).tolist()
                    for f in range(data["kp"].shape[1])]
print(json.dumps(out))
"""


def exported_ckpt(tmp: Path) -> Path:
    return save_checkpoint(tmp / "last.ckpt", CONFIGS["pose_box"], rnn="lstm")


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> tuple[Path, Path]:
    tmp = tmp_path_factory.mktemp("export")
    ckpt = exported_ckpt(tmp)
    out = tmp / "deploy" / "model.onnx"
    run_cli("pedstate.export", f"ckpt_path={ckpt}", f"output={out}", f"hydra.run.dir={tmp / 'run'}", cache=tmp)
    return ckpt, out


def test_export_writes_model_config_and_weights(exported):
    _, out = exported
    meta = json.loads(out.with_suffix(".json").read_text())
    assert meta["groups"] == ["position", "distance", "angle", "angle_dynamic", "box"]
    assert meta["features"] == {"groups": meta["groups"], "dynamic": True, "conf_threshold": 0.2}
    assert meta["net"]["rnn"] == "lstm" and meta["inputs"]["state"] == ["n", 128]
    # the frame graph: poses and boxes in, features computed inside
    assert list(meta["inputs"]) == ["keypoints", "boxes", "ego", "image_width", "state", "history"]
    K = meta["inputs"]["history"][1]
    assert meta["outputs"]["history_out"] == ["n", K] and max(b for _, b in meta["history_layout"].values()) == K
    assert meta["columns"]["position"] == [0, 20] and max(meta["check"].values()) < 1e-5
    assert out.with_suffix(".npz").is_file()


def test_exported_backends_run_without_torch_and_match(exported, tmp_path):
    ckpt, out = exported
    tracks = [make_track(12, seed=s, offset=(150.0 * s, 300.0)) for s in range(3)]
    ids = np.array([5, 11, 2])
    kp, boxes = np.stack([t.keypoints for t in tracks]), np.stack([t.boxes for t in tracks])
    np.savez(tmp_path / "data.npz", ids=ids, kp=kp, boxes=boxes)
    proc = subprocess.run([sys.executable, "-c", NO_TORCH, str(out), str(tmp_path / "data.npz")], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-3000:]
    got = json.loads(proc.stdout)
    ref = OnlineEstimator.from_checkpoint(ckpt, backend="torch")
    want = [ref.update_arrays(f, ids, kp[:, f], boxes[:, f]) for f in range(12)]
    for backend in ("onnx", "numpy"):
        np.testing.assert_allclose(np.array(got[backend]), np.array(want), atol=1e-5, err_msg=backend)


def test_bad_checkpoint_is_named(tmp_path):
    bad = tmp_path / "bad.ckpt"
    bad.write_text("not a checkpoint")
    with pytest.raises(InputError, match="bad.ckpt: checkpoint: cannot be read safely"):
        export(bad, tmp_path / "m.onnx")
    with pytest.raises(ValueError, match="must end in .onnx"):
        export(exported_ckpt(tmp_path), tmp_path / "m.bin")
