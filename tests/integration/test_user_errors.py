"""Every command shows a user's mistake the same way (``pedstate.cli.command``): exit code 2,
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
    "pedstate.view": (["input={tmp}/no_poses", "output={tmp}/view.mp4", RUN], "no_poses: input: not found"),
    "pedstate.report": (["{tmp}/no_sweep"], "no_sweep: sweep_dir: no such directory"),
    "pedstate.calibrate": (["ckpt_path={tmp}/missing.ckpt", "output={tmp}/c.ckpt", RUN], "missing.ckpt"),
    "pedstate.ensemble": (["members=[{tmp}/a.ckpt]", "output={tmp}/e.ckpt", RUN], "members: needs a list of two"),
    "pedstate.link_quality": (["{tmp}/no_sample", "--annotations", "{tmp}"], "no_sample: sample: no such directory"),
    "pedstate.motion": (["show", "{tmp}/no_library"], "no_library: motion.npz: no motion library here"),
    "pedstate.bench": (["--quick", "--out", "{tmp}"], ": --out: is a directory"),
    "pedstate.pretrained": (["--run", "{tmp}/no_run", "--output", "{tmp}/shipped"], "no_run: --run: no config.yaml"),
    "pedstate.compare": (["{tmp}/no_jaad", "--generated", "{tmp}/no_gen"], "no_gen: annotations/: no annotation"),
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


CONFIG_MISTAKES = [  # (command, arguments with one mistake in the config, what the one line must name)
    ("pedstate.train", ["trainer.max_epochs=abc"], "trainer.max_epochs: must be a whole number >= 1, got 'abc'"),
    ("pedstate.train", ["trainer.max_epochs=1e9"], "trainer.max_epochs: must be a whole number >= 1, got 1000000000.0"),
    ("pedstate.train", ["trainer.max_epochs=-1"], "trainer.max_epochs: must be a whole number >= 1, got -1"),
    ("pedstate.train", ["trainer.max_epochs=0"], "trainer.max_epochs: must be a whole number >= 1, got 0"),
    ("pedstate.train", ["trainer.max_epochs=null"], "trainer.max_epochs: must be a whole number >= 1, got None"),
    ("pedstate.predict", ["input={tmp}", "output={tmp}/p.csv", "max_gap=abc"], "max_gap: must be a whole number"),
    ("pedstate.predict", ["input={tmp}", "output={tmp}/p.csv", "min_similarity=5"], "min_similarity: must be a number"),
    ("pedstate.predict", ["input={tmp}", "output={tmp}/p.csv", "min_length=abc"], "min_length: must be a whole number"),
    # Hydra's own errors of the command line
    ("pedstate.train", ["model=nope"], "Could not find 'model/nope' (fix: available options in 'model': gru, lstm)"),
    ("pedstate.train", ["trainer.max_epoch=3"], "trainer.max_epoch: Could not override 'trainer.max_epoch'"),
    ("pedstate.evaluate", ["trainer.max_epochs=[", "plots=false"], "no viable alternative at input '['"),
]


@pytest.mark.parametrize("command,args,names", CONFIG_MISTAKES, ids=[" ".join(a) for _, a, _ in CONFIG_MISTAKES])
def test_a_config_mistake_is_one_line_and_exit_code_2(command, args, names, tmp_path):
    proc = run_cli(command, *(a.format(tmp=tmp_path) for a in args), RUN.format(tmp=tmp_path),
                   cache=tmp_path / "cache", check=False, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr[-2000:]
    errors = [line for line in proc.stderr.splitlines() if line.startswith("error: ")]
    assert len(errors) == 1 and names in errors[0], proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr + proc.stdout and "HYDRA_FULL_ERROR" not in proc.stderr
