"""A run directory from someone else runs no code: evaluate (without ``data=``) and ``train
resume=`` refuse a config.yaml whose targets pedstate's own configs never name, before anything
is built; predict and export never read it. A genuine run still evaluates and resumes."""

from __future__ import annotations

import base64
import json
import pickle
from pathlib import Path

import pytest
from hydra.utils import instantiate
from omegaconf import OmegaConf

from tests.helpers.checkpoints import CONFIGS, save_checkpoint
from tests.helpers.cli import TINY, run_cli
from tests.helpers.files import people, write_alphapose


class Touch:
    """Unpickled, it creates ``path``: the code a shared run directory must never run."""

    def __init__(self, path: Path):
        self.path = str(path)

    def __reduce__(self):
        return open, (self.path, "w")


def attack(marker: Path) -> str:
    """The issue's config.yaml: torch.load of a pickle whose bytes base64 and io build."""
    payload = base64.b64encode(pickle.dumps(Touch(marker))).decode()
    return (f"data:\n  _target_: torch.load\n  f:\n    _target_: io.BytesIO\n    _args_:\n"
            f"      - _target_: base64.b64decode\n        _args_: ['{payload}']\n  weights_only: false\n"
            "loader: {_target_: pedstate.data.PoseDataModule, _partial_: true}\nmodule: {}\n")


@pytest.fixture
def shared_run(tmp_path) -> tuple[Path, Path]:
    """(run directory with the attack and a genuine checkpoint, the marker it would create)."""
    run, marker = tmp_path / "shared_run", tmp_path / "marker"
    (run / "checkpoints").mkdir(parents=True)
    save_checkpoint(run / "checkpoints" / "last.ckpt", CONFIGS["all"])
    (run / "config.yaml").write_text(attack(marker))
    return run, marker


def one_error(proc) -> str:
    assert proc.returncode == 2, proc.stderr[-3000:]
    errors = [line for line in proc.stderr.splitlines() if line.startswith("error: ")]
    assert len(errors) == 1 and "Traceback" not in proc.stderr + proc.stdout, proc.stderr[-3000:]
    return errors[0]


def test_the_attack_is_real_where_the_config_is_instantiated(shared_run):
    """Without the check the payload runs (so the tests below would see its marker)."""
    run, marker = shared_run
    with pytest.raises(Exception):  # noqa: B017 (torch then fails on what the pickle gave it)
        instantiate(OmegaConf.load(run / "config.yaml").data)
    assert marker.exists()


def test_evaluate_refuses_the_attack_by_its_key(shared_run, tmp_path):
    run, marker = shared_run
    proc = run_cli("pedstate.evaluate", f"ckpt_path={run}/checkpoints/last.ckpt", "plots=false",
                   f"hydra.run.dir={tmp_path}/ev", cache=tmp_path / "cache", check=False, cwd=tmp_path)
    line = one_error(proc)
    assert "config.yaml: data._target_: builds torch.load" in line and "data=" in line, line
    assert not marker.exists()


def test_resume_refuses_the_attack_by_its_key(shared_run, tmp_path):
    run, marker = shared_run
    proc = run_cli("pedstate.train", f"resume={run}", cache=tmp_path / "cache", check=False, cwd=tmp_path)
    line = one_error(proc)
    assert "config.yaml: data._target_: builds torch.load" in line, line
    assert not marker.exists()


def test_resume_refuses_a_target_inside_args(shared_run, tmp_path):
    """The same attack, its outer target a pedstate one: the nested target is named."""
    run, marker = shared_run
    text = (run / "config.yaml").read_text()
    (run / "config.yaml").write_text(text.replace("_target_: torch.load", "_target_: pedstate.data.SyntheticSource", 1))
    proc = run_cli("pedstate.train", f"resume={run}", cache=tmp_path / "cache", check=False, cwd=tmp_path)
    assert "data.f._target_: builds io.BytesIO" in one_error(proc)
    assert not marker.exists()


def test_resume_of_a_malformed_config_is_one_line(shared_run, tmp_path):
    run, _ = shared_run
    (run / "config.yaml").write_text("data: {a: 1\n")
    line = one_error(run_cli("pedstate.train", f"resume={run}", cache=tmp_path / "cache", check=False, cwd=tmp_path))
    assert "config.yaml: config: cannot be read" in line, line


def test_predict_and_export_never_read_the_run_config(shared_run, tmp_path):
    run, marker = shared_run
    poses = write_alphapose(tmp_path / "poses.json", people())
    run_cli("pedstate.predict", f"ckpt_path={run}/checkpoints/last.ckpt", f"input={poses}",
            f"output={tmp_path}/preds.csv", f"hydra.run.dir={tmp_path}/pr", cache=tmp_path / "cache", cwd=tmp_path)
    run_cli("pedstate.export", f"ckpt_path={run}/checkpoints/last.ckpt", f"output={tmp_path}/model.onnx",
            f"hydra.run.dir={tmp_path}/ex", cache=tmp_path / "cache", cwd=tmp_path)
    assert (tmp_path / "preds.csv").is_file() and (tmp_path / "model.onnx").is_file()
    assert not marker.exists()


def test_a_genuine_run_still_evaluates_and_resumes(tmp_path):
    run, cache = tmp_path / "run", tmp_path / "cache"
    run_cli("pedstate.train", *TINY, "trainer.max_epochs=1", "test=false", f"hydra.run.dir={run}", cache=cache)
    run_cli("pedstate.evaluate", f"ckpt_path={run}/checkpoints/last.ckpt", "plots=false",
            f"hydra.run.dir={tmp_path}/ev", cache=cache, cwd=tmp_path)
    assert json.loads((tmp_path / "ev" / "metrics.json").read_text())["data"]["num_videos"] == 10
    run_cli("pedstate.train", f"resume={run}", "trainer.max_epochs=2", cache=cache, cwd=tmp_path)
    assert json.loads((run / "metrics.json").read_text())["epochs"] == 2
