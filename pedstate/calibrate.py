"""Calibrate a checkpoint's P(walking): ``python -m pedstate.calibrate [ckpt_path=...] output=<file>``.

Fits the network's temperature on the validation subset of the checkpoint's own data (or
``data=...``) and writes the checkpoint with it (``pedstate.evaluation.calibrate``). A training run
does this by itself after training; this is for checkpoints written before, such as the shipped
model's. Without ``ckpt_path``: the shipped model's checkpoint.

Examples:
    python -m pedstate.calibrate ckpt_path=<run>/checkpoints/<best>.ckpt output=<run>/checkpoints/<best>.ckpt
    python -m pedstate.calibrate output=/tmp/model.ckpt    # the shipped model, on its own data's validation split
"""

from __future__ import annotations

from pedstate.cli import command


@command("calibrate")
def main(cfg) -> float:
    from pedstate.evaluation.calibration_run import calibrate_from_config

    return calibrate_from_config(cfg)


if __name__ == "__main__":
    main()
