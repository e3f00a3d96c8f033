"""User mistakes on the command line: one clear message naming the key, exit 2, no traceback."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.helpers.cli import TINY, run_cli


@pytest.fixture(scope="module")
def cache(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("cache")


@pytest.mark.parametrize("override,says", [
    ("model.hidden_size=big", "model.hidden_size must be a positive integer"),
    ("model.dropout=1.5", "model.dropout must be a number in [0, 1)"),
    ("features.dynamic=maybe", "features.dynamic must be true or false"),
    ("features.groups=[position,wings]", "unknown or empty groups ['wings']"),
    ("loader.balance=oversample", "loader.balance must be one of"),
    ("data=jaad", "data.root"),  # a required value left out
])  # fmt: skip
def test_bad_override_gets_one_clear_message(cache, tmp_path, override, says):
    tiny = [o for o in TINY if not o.startswith("data.")] if override.startswith("data=") else TINY
    proc = run_cli("pedstate.train", *tiny, override, f"hydra.run.dir={tmp_path}/run", cache=cache, check=False)
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert says in proc.stderr
    assert "Traceback" not in proc.stderr


@pytest.fixture(scope="module")
def no_angle_checkpoint(cache, tmp_path_factory) -> Path:
    run = tmp_path_factory.mktemp("no_angle")
    run_cli("pedstate.train", *TINY, "trainer.max_epochs=1", "features=no_angle", f"hydra.run.dir={run}", cache=cache)
    return run / "checkpoints" / "last.ckpt"


@pytest.mark.parametrize("key", ["ckpt_path", "init_weights"])
@pytest.mark.parametrize("change,says", [
    ("features=all", "checkpoint was trained with features"),
    ("model.hidden_size=8", "checkpoint's network is"),
])  # fmt: skip
def test_checkpoint_of_another_configuration_is_refused(cache, tmp_path, no_angle_checkpoint, key, change, says):
    proc = run_cli("pedstate.train", *TINY, "features=no_angle", change, f"{key}={no_angle_checkpoint}",
                   f"hydra.run.dir={tmp_path}/b",
                   cache=cache, check=False)
    assert proc.returncode == 2
    assert says in proc.stderr and "Traceback" not in proc.stderr
