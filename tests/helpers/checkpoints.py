"""Small checkpoints shaped like real training output, for the online/export/predict tests."""

from __future__ import annotations

from dataclasses import asdict
from functools import partial
from pathlib import Path

import lightning as L
import torch

from pedstate.features import FeatureConfig, group_dims
from pedstate.model import MotionStateNet
from pedstate.training.module import MotionStateModule

# Feature configurations as conf/features/*.yaml define them.
CONFIGS = {
    "all": FeatureConfig(),
    "no_dynamic": FeatureConfig(groups=["position", "distance", "angle"], dynamic=False),
    "box": FeatureConfig(groups=["box"]),
    "pose_box": FeatureConfig(groups=["position", "distance", "angle", "angle_dynamic", "box"]),
    "pose_scale": FeatureConfig(groups=["position", "distance", "angle", "angle_dynamic", "scale"]),
    "pose_relative": FeatureConfig(groups=["position", "distance", "angle", "angle_dynamic", "scale", "relative",
                                           "relative_distance"]),
    "pose_drift": FeatureConfig(groups=["position", "distance", "angle", "angle_dynamic", "scale", "drift"]),
    "pose_age": FeatureConfig(groups=["position", "distance", "angle", "angle_dynamic", "scale", "age"]),
}


def make_net(cfg: FeatureConfig, rnn: str = "gru", seed: int = 0, **kwargs) -> MotionStateNet:
    """An eval-mode network with random weights and non-trivial BatchNorm statistics."""
    torch.manual_seed(seed)
    net = MotionStateNet(group_dims(cfg), rnn=rnn, **kwargs)
    with torch.no_grad():
        for emb in net.embed.values():
            emb.norm.running_mean.uniform_(-0.5, 0.5)
            emb.norm.running_var.uniform_(0.05, 2.0)
            emb.norm.weight.uniform_(0.5, 2.0)
            emb.norm.bias.uniform_(-0.5, 0.5)
            emb.linear.weight.mul_(3.0)
    return net.eval()


def save_checkpoint(path: Path, cfg: FeatureConfig, rnn: str = "gru", seed: int = 0, **kwargs) -> Path:
    """Written by Lightning itself, so it has the structure of a training run's checkpoint."""
    module = MotionStateModule(make_net(cfg, rnn, seed, **kwargs), partial(torch.optim.Adam, lr=1e-3),
                               features=asdict(cfg))
    trainer = L.Trainer(accelerator="cpu", logger=False, enable_progress_bar=False, enable_model_summary=False,
                        enable_checkpointing=False)
    trainer.strategy.connect(module)
    trainer.save_checkpoint(path)
    return path
