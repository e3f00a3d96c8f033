"""Loading a trained network back from a Lightning checkpoint, without unpickling code."""

from __future__ import annotations

from pathlib import Path

import torch

from pedstate.errors import InputError
from pedstate.features import FeatureConfig, group_dims
from pedstate.model import MotionStateNet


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
    if not isinstance(ckpt, dict):
        raise InputError(path, "checkpoint", f"holds a {type(ckpt).__name__}, not a checkpoint (a dict of weights "
                         "and hyper_parameters)", "use a checkpoint written by pedstate.train")
    hp = ckpt.get("hyper_parameters", {})
    if not isinstance(hp, dict) or not isinstance(hp.get("net"), dict) or not isinstance(hp.get("features"), dict):
        raise InputError(path, "hyper_parameters", "no network/feature configuration stored",
                         "use a checkpoint written by pedstate.train")
    if not isinstance(ckpt.get("state_dict"), dict):
        raise InputError(path, "state_dict", "no weights stored", "use a checkpoint written by pedstate.train")
    net_cfg = dict(hp["net"])
    try:
        net = MotionStateNet(net_cfg.pop("group_dims"), **net_cfg)
        features = FeatureConfig(**hp["features"])
    except (KeyError, TypeError, ValueError) as err:
        raise InputError(path, "hyper_parameters", f"not a network/feature configuration pedstate knows ({err})",
                         "use a checkpoint written by pedstate.train") from None
    state = with_temperature({k.removeprefix("net."): v for k, v in ckpt["state_dict"].items() if k.startswith("net.")})
    try:
        net.load_state_dict(state)
    except RuntimeError as err:  # torch lists every missing, unexpected and mis-shaped tensor
        raise InputError(path, "state_dict", "the weights do not fit the network its hyper_parameters describe: "
                         + " ".join(str(err).split())[:400], "use the checkpoint as pedstate.train wrote it") from None
    if group_dims(features) != net.config.group_dims:
        raise InputError(path, "hyper_parameters.features",
                         f"features {features.groups} give inputs {group_dims(features)}, the network takes "
                         f"{net.config.group_dims}", "use the checkpoint as pedstate.train wrote it")
    check_finite_weights(net, path)
    return net.eval(), features, hp


def with_temperature(state: dict, prefix: str = "") -> dict:
    """A network state_dict with ``temperature`` 1.0 (no calibration) added where it has none, as
    checkpoints written before the net had that buffer do; a non-positive one is refused later.

    >>> float(with_temperature({"head.bias": torch.zeros(2)})["temperature"])
    1.0
    """
    key = prefix + "temperature"
    if key not in state and any(k.startswith(prefix) for k in state):
        state = {**state, key: torch.tensor(1.0)}
    return state


def check_finite_weights(net: torch.nn.Module, path) -> None:
    """A network with a NaN or infinite weight predicts NaN (or, on some backends, plausible
    numbers): refuse it by name rather than score with it."""
    for name, tensor in [*net.named_parameters(), *net.named_buffers()]:
        if tensor.is_floating_point() and not torch.isfinite(tensor).all():
            bad = int((~torch.isfinite(tensor)).sum())
            raise InputError(path, f"state_dict net.{name}", f"{bad} non-finite value(s) (NaN or infinite)",
                             "the run diverged or the file is damaged; use an earlier checkpoint of a healthy run")
    t = getattr(net, "temperature", None)
    if t is not None and not float(t) > 0:
        raise InputError(path, "state_dict net.temperature", f"must be > 0, got {float(t)}",
                         "refit it: python -m pedstate.calibrate ckpt_path=<checkpoint>")
