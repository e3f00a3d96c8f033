"""`motion=library` and `motion=mixed` train from the packaged motion library."""

from __future__ import annotations

import json

import pytest

from tests.helpers.cli import TINY, run_cli


@pytest.mark.parametrize("motion,fraction", [("library", 1.0), ("mixed", 0.8)])
def test_a_tiny_run_trains_on_library_motion(tmp_path, motion, fraction):
    run = tmp_path / "run"
    run_cli("pedstate.train", *TINY, "data.num_videos=8", f"motion={motion}", f"hydra.run.dir={run}",
            cache=tmp_path / "cache")
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["epochs"] == 2 and 0 <= metrics["test"]["balanced_accuracy"] <= 1
    (generated,) = (tmp_path / "cache" / "synthetic").glob("*/params.json")
    assert json.loads(generated.read_text())["library_fraction"] == fraction
    assert "library_fraction: " + str(fraction) in (run / "config.yaml").read_text()
