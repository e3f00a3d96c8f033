"""Export a trained model for deployment: ``python -m pedstate.export ckpt_path=... [output=model.onnx]``.

Writes model.onnx (the frame graph: features and network of one frame in one ONNX graph), model.json
and model.npz side by side, enough to run ``OnlineEstimator.from_export`` (or ``examples/run_graph.py``,
onnxruntime and numpy alone) without torch, then checks them against the torch step
(``pedstate.online.export``). Without ``ckpt_path``: the shipped model.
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
    log.info("wrote %s (the frame graph: inputs %s), %s, %s (groups %s, state %d, history %d); max difference "
             "to torch: %s", out, list(meta["inputs"]), out.with_suffix(".json"), out.with_suffix(".npz"),
             meta["groups"], meta["inputs"]["state"][1], meta["outputs"].get("history_out", [0, 0])[1], meta["check"])


if __name__ == "__main__":
    main()
