"""predict stopped by Ctrl-C (SIGINT) or SIGTERM mid-run: one line, exit code 128 + the signal,
no traceback, no temporary file, and the earlier output as it was."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.helpers.cli import ROOT, cli_env
from tests.helpers.files import people, write_alphapose


@pytest.fixture(scope="module")
def many_clips(tmp_path_factory) -> Path:
    """Enough clips that predict is still writing when the signal comes."""
    poses = tmp_path_factory.mktemp("poses")
    tracks = people()
    for k in range(300):
        write_alphapose(poses / f"clip_{k:03d}.json", tracks)
    return poses


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_mid_predict_is_one_line_and_leaves_no_tmp(many_clips, tmp_path, sig):
    out = tmp_path / "preds.csv"
    out.write_text("earlier output\n")
    args = [sys.executable, "-m", "pedstate.predict", f"input={many_clips}", f"output={out}", "backend=numpy",
            f"hydra.run.dir={tmp_path / 'run'}"]
    # Ctrl-C's default action in the child: a shell's background job (nohup ... &) ignores SIGINT,
    # and the child would inherit that
    proc = subprocess.Popen(args, cwd=ROOT, env=cli_env(tmp_path / "cache"), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.default_int_handler))
    deadline = time.time() + 120
    while not list(tmp_path.glob(".preds.csv.*.tmp")) and proc.poll() is None and time.time() < deadline:
        time.sleep(0.01)
    assert proc.poll() is None, "predict ended before it was stopped: give it more clips"
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 128 + sig, stderr[-3000:]
    errors = [line for line in stderr.splitlines() if line.startswith("error: ")]
    assert len(errors) == 1 and f"stopped by {signal.Signals(sig).name}" in errors[0], stderr[-3000:]
    assert "Traceback" not in stdout + stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cache", "preds.csv", "run"]
    assert out.read_text() == "earlier output\n"
