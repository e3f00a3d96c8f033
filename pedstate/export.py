"""Export a trained model for deployment: ``python -m pedstate.export ckpt_path=... [output=model.onnx]``.

Writes model.onnx, model.json and model.npz side by side, enough to run
``OnlineEstimator.from_export`` without torch, then checks both exported backends against the
torch step (``pedstate.online.export``). Without ``ckpt_path``: the shipped model.
"""

from __future__ import annotations

import logging
from pathlib import Path

from pedstate.cli import command

log = logging.getLogger(__name__)


@command("export")
def main(cfg) -> None:
    from pedstate.locations import pretrained_checkpoint
    from pedstate.online.export import export

    meta = export(cfg.ckpt_path or pretrained_checkpoint(), cfg.output, cfg.opset, cfg.tolerance)
    out = Path(cfg.output)
    log.info("wrote %s, %s, %s (groups %s, %d inputs, state %d); max difference to torch: %s", out,
             out.with_suffix(".json"), out.with_suffix(".npz"), meta["groups"], meta["inputs"]["features"][1],
             meta["inputs"]["state"][1], meta["check"])


if __name__ == "__main__":
    main()
