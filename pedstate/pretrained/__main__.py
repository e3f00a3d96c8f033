"""Rebuild the shipped model: ``python -m pedstate.pretrained [--output DIR] [--seeds 0,1,2] [override ...]``.

Trains the shipped recipe (``pedstate.training.shipped.RECIPE``, then the overrides given) once
per member (the default data, and ``data.step_width=drawn``) and seed (seed 0), merges the runs
into one model (the mean of their logits), calibrates, tests and exports it, and puts the six
files in place only when all are written.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pedstate.cli import command
from pedstate.errors import InputError
from pedstate.locations import PRETRAINED, PRETRAINED_FILES
from pedstate.rundir import RunDir


def seeds(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(s) for s in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"seeds are integers separated by commas, e.g. 0,1,2; got {text!r}") from None


@command("train", hydra=False)  # its overrides are the training config's
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m pedstate.pretrained", description=__doc__.splitlines()[0])
    ap.add_argument("--output", type=Path, default=PRETRAINED, help="where the six files go (default: the package)")
    ap.add_argument("--seeds", type=seeds, default=None,
                    help="each member trained once per seed, all merged into one model: e.g. 0,1,2 (default: 0)")
    ap.add_argument("--run", type=Path, action="append", dest="runs", default=None,
                    help="a finished run of the recipe (python -m pedstate.train features=pose_age "
                         "loader.windows_from_start=true callbacks=averaged data.parked_fraction=0.5 seed=N "
                         "[data.step_width=drawn]) to merge "
                         "instead of training; once per run")
    ap.add_argument("overrides", nargs="*", help="training overrides, e.g. data.num_videos=120")
    args = ap.parse_args(argv)
    for run in args.runs or []:
        if not RunDir(run).config.is_file():
            raise InputError(run, "--run", "no config.yaml here: not a pedstate run directory",
                             "pass a finished run of the recipe, e.g. outputs/train/runs/<run>")
    from pedstate.training.shipped import SEEDS, build_shipped

    metrics = build_shipped(args.output, args.overrides, args.seeds or SEEDS, args.runs)
    test = metrics.get("test", {})
    print(f"wrote {', '.join(PRETRAINED_FILES)} to {args.output}; test balanced accuracy {test.get('balanced_accuracy')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
