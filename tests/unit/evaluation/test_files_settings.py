"""`evaluate input=... labels=...` reads its settings once and checks them before any file is read
or model loaded: predict's own (format, state rule, linking), then its own (perturb=)."""

from __future__ import annotations

from pathlib import Path

import pytest
from omegaconf import OmegaConf

from pedstate.errors import InputError
from pedstate.evaluation.files import evaluate_files

ROOT = Path(__file__).resolve().parents[3]


@pytest.mark.parametrize("override, says", [
    ({"format": "yolo"}, "format: unknown pose format 'yolo'"),
    ({"threshold": "abc"}, "threshold: must be a number in [0, 1]"),
    ({"hysteresis": {"enter": 0.2, "leave": 0.8}}, "hysteresis: hysteresis needs 0 <= leave <= enter <= 1"),
    ({"max_gap": -1}, "max_gap: must be a whole number >= 0"),
    ({"perturb": ["hips_wide"]}, "perturb: unknown perturbation 'hips_wide'"),
    ({"group_by": "("}, "group_by: not a regular expression"),
])  # fmt: skip
def test_bad_settings_are_named_before_any_file_is_read(tmp_path, override, says):
    base = OmegaConf.load(ROOT / "conf" / "evaluate.yaml")
    for key in ("defaults", "hydra"):
        base.pop(key, None)
    cfg = OmegaConf.merge(base, {"ckpt_path": str(tmp_path / "none.ckpt"), "input": str(tmp_path / "no_poses"),
                                 "labels": str(tmp_path / "no_labels.csv"), "paths": {"output_dir": str(tmp_path)}},
                          override)
    with pytest.raises(InputError) as err:
        evaluate_files(cfg)
    assert says in str(err.value)
    assert not (tmp_path / "predictions.csv").exists()
