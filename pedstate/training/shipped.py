"""The shipped model rebuilt (``python -m pedstate.pretrained [--output DIR] [override ...]``).

Runs the default training with the ``scale`` group and averaged weights (``RECIPE``; then the
overrides given, seed 0 unless one is given), keeps its best checkpoint's weights and
configuration, exports them and writes the six files of ``pedstate.pretrained`` into a
temporary directory, then puts them in place of the old ones only when all are written.
Training on CPU is deterministic, so the same command gives the same files (tested on a small
run).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from pedstate.locations import PRETRAINED_FILES

# The default run, with the scale group (approach and retreat show where the legs move mostly in
# depth: better on real people than the paper's four alone in 5 of 6 runs, within 0.01 on the
# generated test) and averaged weights (steadier calls head-on), on the default data, whose
# pedestrians move four in five as recorded people do (motion=mixed); docs/synthetic.md.
RECIPE = ("features=pose_scale", "callbacks=averaged")


def strip_checkpoint(src: Path, dst: Path) -> None:
    """Only what ``load_checkpoint`` reads: weights and hyperparameters, no optimizer or loop state."""
    import torch

    ckpt = torch.load(src, map_location="cpu", weights_only=True)
    torch.save({"state_dict": ckpt["state_dict"], "hyper_parameters": ckpt["hyper_parameters"],
                "epoch": ckpt.get("epoch")}, dst)


def build(output: Path, overrides: list[str]) -> dict:
    """Train, then write PRETRAINED_FILES into ``output``; returns the run's metrics."""
    from pedstate.online.export import export

    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".pretrained-", dir=output.parent) as tmp:
        run, new = Path(tmp) / "run", Path(tmp) / "model"
        new.mkdir()
        cmd = [sys.executable, "-m", "pedstate.train", *RECIPE, *overrides, f"hydra.run.dir={run}"]
        print("+", " ".join(cmd), flush=True)
        subprocess.run(cmd, check=True)
        best = sorted((run / "checkpoints").glob("best-*.ckpt"))
        if not best:
            raise RuntimeError(f"{run}: the training run wrote no best checkpoint")
        strip_checkpoint(best[-1], new / "model.ckpt")
        export(new / "model.ckpt", new / "model.onnx")
        meta = json.loads((new / "model.json").read_text())
        meta["checkpoint"] = "model.ckpt"  # not the temporary path it was exported from
        (new / "model.json").write_text(json.dumps(meta, indent=2))
        # the run's own record, its temporary directory named as such rather than by a path that is gone
        (new / "config.yaml").write_text((run / "config.yaml").read_text().replace(str(run), "<run>"))
        metrics = json.loads((run / "metrics.json").read_text().replace(str(run), "<run>"))
        metrics["trained_by"] = "python -m pedstate.pretrained " + " ".join(overrides)
        (new / "metrics.json").write_text(json.dumps(metrics, indent=2))
        output.mkdir(exist_ok=True)
        for name in PRETRAINED_FILES:  # all six written: only now replace the old ones, each rename atomic
            os.replace(new / name, output / name)
    return metrics
