"""examples/run_graph.py, with onnxruntime and numpy alone, reproduces predict's p_walking."""

from __future__ import annotations

import shutil
import subprocess
import sys

import pytest

from pedstate.locations import pretrained_export
from pedstate.online.export import export
from pedstate.prediction.stream import predict_files
from tests.helpers.checkpoints import CONFIGS, save_checkpoint
from tests.helpers.cli import ROOT
from tests.helpers.files import config, people, write_alphapose
from tests.helpers.tracks import SHARED

# pedstate and torch made unimportable: the runner must not need them
NO_PEDSTATE = ("import runpy, sys; sys.modules['pedstate'] = sys.modules['torch'] = None; sys.argv = sys.argv[1:]; "
               "runpy.run_path(sys.argv[0], run_name='__main__')")
RUNNER = str(ROOT / "examples" / "run_graph.py")


def run_runner(model, clips, reference):
    proc = subprocess.run([sys.executable, "-c", NO_PEDSTATE, RUNNER, str(model), *map(str, clips), "--compare",
                           str(reference)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr[-3000:]
    return proc.stdout


@pytest.mark.parametrize("model", ["shipped", "pose_box", "pose_drift", "pose_age"])
def test_runner_reproduces_predict(model, tmp_path):
    clip = write_alphapose(tmp_path / "clip.json", people())
    if model == "shipped":
        onnx = pretrained_export()
    else:  # the box group: boxes, ego and image width are graph inputs; the drift group: the image width
        onnx = tmp_path / "deploy" / "model.onnx"
        export(save_checkpoint(tmp_path / "last.ckpt", CONFIGS[model], rnn="lstm"), onnx)
    predict_files(config(onnx, clip, tmp_path / "preds.csv"))
    out = run_runner(onnx, [clip], tmp_path / "preds.csv")
    assert "over 65 rows" in out  # 40 + 25 frames of the two tracks


def test_runner_reproduces_predict_on_realdev(tmp_path):
    clips = sorted((SHARED / "realdev" / "clips").glob("*.json"))[:2]
    if not clips:
        pytest.skip("../shared/realdev is not present")
    for c in clips:
        shutil.copy(c, tmp_path)
    predict_files(config(pretrained_export(), tmp_path, tmp_path / "preds.csv"))
    run_runner(pretrained_export(), sorted(tmp_path.glob("*.json")), tmp_path / "preds.csv")
