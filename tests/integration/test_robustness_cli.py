"""`python -m pedstate.evaluate input=... labels=... perturb=...` from the command line: Hydra's
list and set syntax, one progress line per perturbation, and a wrong name as a one-line error."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from tests.helpers.checkpoints import CONFIGS, save_checkpoint
from tests.helpers.cli import run_cli
from tests.helpers.files import people, write_alphapose


@pytest.fixture(scope="module")
def labelled(tmp_path_factory) -> tuple[Path, Path, Path]:
    root = tmp_path_factory.mktemp("cli")
    poses = root / "poses"
    poses.mkdir()
    write_alphapose(poses / "walk_c00_side.json", people())
    labels = root / "labels.csv"
    with open(labels, "w", newline="") as f:
        csv.writer(f).writerows([("clip", "track", "frame", "action"),
                                 *[("walk_c00_side", 3, i, "walking") for i in range(40)],
                                 *[("walk_c00_side", 8, i, "standing") for i in range(12, 25)]])
    return save_checkpoint(root / "last.ckpt", CONFIGS["pose_box"]), poses, labels


def test_perturb_takes_a_list_of_names_and_sets_and_logs_a_line_for_each(labelled, tmp_path):
    ckpt, poses, labels = labelled
    proc = run_cli("pedstate.evaluate", f"ckpt_path={ckpt}", f"input={poses}", f"labels={labels}", "backend=numpy",
                   "plots=false", "perturb=[mirrored,fps]", f"hydra.run.dir={tmp_path / 'ev'}", cache=tmp_path)
    m = json.loads((tmp_path / "ev" / "metrics.json").read_text())
    assert list(m["robustness"]["perturbations"]) == ["mirrored", "fps_15", "fps_25", "fps_60"]
    log = proc.stdout + proc.stderr
    assert all(f"{name}: balanced accuracy " in log for name in ("mirrored", "fps_15", "fps_25", "fps_60"))
    assert "| group | unperturbed | mirrored | fps_15 | fps_25 | fps_60 |" in (tmp_path / "ev" / "robustness.md").read_text()


def test_an_unknown_perturbation_is_a_one_line_error(labelled, tmp_path):
    ckpt, poses, labels = labelled
    proc = run_cli("pedstate.evaluate", f"ckpt_path={ckpt}", f"input={poses}", f"labels={labels}", "perturb=hips",
                   f"hydra.run.dir={tmp_path / 'ev'}", cache=tmp_path, check=False)
    assert proc.returncode == 2 and "perturb: unknown perturbation 'hips'" in proc.stderr
    assert "Traceback" not in proc.stderr
