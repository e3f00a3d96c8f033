"""Running the command-line entry points for real, in subprocesses."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
# Tiny runs: few videos, short epochs, no progress bar noise, no end-of-run figures (a few
# seconds each; the tests that check figures turn them back on with plots=true). Procedural
# motion: in 10 videos the library's short walks can leave a split with one class only
# (tests/integration/test_motion_training.py trains on the library).
TINY = ["data.num_videos=10", "motion=procedural", "trainer.max_epochs=2", "trainer.enable_progress_bar=false",
        "plots=false"]


def cli_env(cache: Path) -> dict:
    path = os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))
    return {**os.environ, "PEDSTATE_CACHE": str(cache), "PYTHONUNBUFFERED": "1", "OMP_NUM_THREADS": "1",
            "PYTHONPATH": path}


def run_cli(module: str, *overrides: str, cache: Path, check: bool = True, timeout: int = 300, cwd: Path = ROOT):
    proc = subprocess.run([sys.executable, "-m", module, *overrides], cwd=cwd, env=cli_env(cache),
                          capture_output=True, text=True, timeout=timeout)
    if check and proc.returncode != 0:
        raise AssertionError(f"{module} {' '.join(overrides)} failed ({proc.returncode}):\n{proc.stderr[-4000:]}")
    return proc
