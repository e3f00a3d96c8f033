"""Every command shows a user's mistake the same way (``pedstate.cli.user_facing``): exit code 2,
one line naming the file or the key, no traceback; ``HYDRA_FULL_ERROR=1`` gives the traceback."""

from __future__ import annotations

import os

import pytest

from tests.helpers.cli import run_cli

RUN = "hydra.run.dir={tmp}/run"
MISTAKES = {  # command -> (its arguments with one mistake, what the message must name)
    "pedstate.train": (["data=jaad", RUN], "data.root"),
    "pedstate.evaluate": (["ckpt_path={tmp}/missing.ckpt", RUN], "missing.ckpt"),
    "pedstate.predict": (["input={tmp}/no_poses", "output={tmp}/preds.csv", RUN], "no_poses: input: not found"),
    "pedstate.export": (["ckpt_path={tmp}/missing.ckpt", "output={tmp}/model.onnx", RUN], "missing.ckpt"),
    "pedstate.report": (["{tmp}/no_sweep"], "no_sweep: sweep_dir: no such directory"),
}


@pytest.mark.parametrize("command", sorted(MISTAKES))
def test_a_mistake_is_one_line_and_exit_code_2(command, tmp_path):
    args, names = MISTAKES[command]
    proc = run_cli(command, *(a.format(tmp=tmp_path) for a in args), cache=tmp_path / "cache", check=False,
                   cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr[-2000:]
    errors = [line for line in proc.stderr.splitlines() if line.startswith("error: ")]
    assert len(errors) == 1 and names in errors[0], proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr + proc.stdout


def test_hydra_full_error_shows_the_traceback(tmp_path, monkeypatch):
    monkeypatch.setitem(os.environ, "HYDRA_FULL_ERROR", "1")
    proc = run_cli("pedstate.evaluate", f"ckpt_path={tmp_path}/missing.ckpt", f"hydra.run.dir={tmp_path}/run",
                   cache=tmp_path / "cache", check=False, cwd=tmp_path)
    assert proc.returncode == 1 and "Traceback" in proc.stderr and "InputError" in proc.stderr
