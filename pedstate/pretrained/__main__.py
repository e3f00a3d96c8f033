"""Rebuild the shipped model: ``python -m pedstate.pretrained [--output DIR] [override ...]``.

Trains the shipped recipe (``pedstate.training.shipped.RECIPE``, then the overrides given),
exports its best checkpoint and puts the six files in place only when all are written.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pedstate.cli import user_facing
from pedstate.locations import PRETRAINED, PRETRAINED_FILES


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m pedstate.pretrained", description=__doc__.splitlines()[0])
    ap.add_argument("--output", type=Path, default=PRETRAINED, help="where the six files go (default: the package)")
    ap.add_argument("overrides", nargs="*", help="training overrides, e.g. data.num_videos=120")
    args = ap.parse_args(argv)
    with user_facing("train"):
        from pedstate.training.shipped import build

        metrics = build(args.output, args.overrides)
    test = metrics.get("test", {})
    print(f"wrote {', '.join(PRETRAINED_FILES)} to {args.output}; test balanced accuracy {test.get('balanced_accuracy')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
