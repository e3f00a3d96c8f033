"""Loading a trained network back from a Lightning checkpoint, without unpickling code."""

from __future__ import annotations

from pathlib import Path

import torch

from pedstate.features import FeatureConfig
from pedstate.model import MotionStateNet
from pedstate.tracks.errors import InputError


def load_checkpoint(path: str | Path, map_location: str = "cpu") -> tuple[MotionStateNet, FeatureConfig, dict]:
    """(network in eval mode, its feature configuration, the checkpoint's hparams).

    ``weights_only=True``: tensors and plain containers only, so a checkpoint cannot run code.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "ckpt_path", "checkpoint not found", "pass ckpt_path=<run dir>/checkpoints/last.ckpt")
    try:
        ckpt = torch.load(path, map_location=map_location, weights_only=True)
    except Exception as err:  # noqa: BLE001 (torch raises many types for bad files)
        raise InputError(path, "checkpoint", f"cannot be read safely ({type(err).__name__}: {err})",
                         "use a checkpoint written by pedstate.train") from None
    hp = ckpt.get("hyper_parameters", {})
    if "net" not in hp or "features" not in hp:
        raise InputError(path, "hyper_parameters", "no network/feature configuration stored",
                         "use a checkpoint written by pedstate.train")
    net_cfg = dict(hp["net"])
    net = MotionStateNet(net_cfg.pop("group_dims"), **net_cfg)
    state = {k.removeprefix("net."): v for k, v in ckpt["state_dict"].items() if k.startswith("net.")}
    net.load_state_dict(state)
    return net.eval(), FeatureConfig(**hp["features"]), hp
