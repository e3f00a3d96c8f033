"""DDP: a real 2-process training on CPU (gloo), and evaluation that scores every frame once."""

from __future__ import annotations

import json
from types import SimpleNamespace

import pytest
from hydra import compose, initialize_config_dir

from pedstate.data import PoseDataModule
from pedstate.features import FeatureConfig
from pedstate.synthetic.workload import GaitTracks
from tests.helpers.cli import ROOT, run_cli

SIZES = {"train_frames": 3000, "val_frames": 1500, "test_frames": 1500}
DATA = ["~data", "+data._target_=pedstate.synthetic.workload.GaitTracks",
        *(f"+data.{k}={v}" for k, v in SIZES.items())]  # fmt: skip


def labelled_frames(subset: str) -> int:
    return sum(int((t.labels >= 0).sum()) for t in GaitTracks(**SIZES).load()[subset])


def test_ddp_cpu_trains_and_scores_every_frame_once(tmp_path):
    run = tmp_path / "run"
    run_cli("pedstate.train", "trainer=ddp_cpu", "trainer.max_epochs=2", "trainer.enable_progress_bar=false",
            *DATA, f"hydra.run.dir={run}", cache=tmp_path / "cache", timeout=400)
    m = json.loads((run / "metrics.json").read_text())
    assert m["epochs"] == 2
    # Lightning's default DistributedSampler would pad the 2 shards with repeated tracks.
    assert m["test"]["frames"] == m["majority_baseline"]["frames"] == labelled_frames("test")
    assert m["val"]["frames"] == labelled_frames("val")
    assert not list(tmp_path.glob("run*/**/metrics.json"))[1:], "more than one process wrote metrics"


@pytest.mark.parametrize("world", [2, 3, 7])
def test_eval_shards_cover_each_track_once(world):
    dm = PoseDataModule(GaitTracks(3000, 3000, 0), FeatureConfig(groups=["box"]))
    dm.setup()
    seen = []
    for rank in range(world):
        dm.trainer = SimpleNamespace(world_size=world, global_rank=rank)
        seen += [i for i in dm.eval_loader("val").sampler]
    assert sorted(seen) == list(range(len(dm.tracks["val"])))
    dm.trainer = SimpleNamespace(world_size=len(dm.tracks["val"]) + 1, global_rank=0)
    with pytest.raises(ValueError, match="tracks cannot be shared"):
        dm.eval_loader("val")


@pytest.mark.parametrize("name,expect", [
    ("ddp", {"strategy": "ddp", "accelerator": "gpu", "sync_batchnorm": True}),
    ("ddp_cpu", {"strategy": "ddp", "accelerator": "cpu", "devices": 2, "sync_batchnorm": False}),
    ("gpu", {"accelerator": "gpu", "precision": "32-true"}),
])  # fmt: skip
def test_trainer_configs_compose(name, expect):
    with initialize_config_dir(str(ROOT / "conf"), version_base=None):
        cfg = compose("train", overrides=[f"trainer={name}"])
    assert {k: cfg.trainer[k] for k in expect} == expect
