"""CLI: python -m pedstate.synthetic [--num-videos N] [--seed S] [--root DIR] [--workers W]

Generates (or reuses) the synthetic dataset and prints its statistics; by default the one a
default training run uses (conf/data/default.yaml, under the same cache). Its box dynamics beside
those of a JAAD tree's train and val videos: python -m pedstate.compare <JAAD> --generated <dataset>.
"""

import argparse
import sys
import time

from pedstate.cli import command
from pedstate.locations import cache_dir
from pedstate.synthetic import NUM_VIDEOS, dataset_stats, format_stats, generate


@command("synthetic", hydra=False)
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m pedstate.synthetic", description=__doc__)
    ap.add_argument("--num-videos", type=int, default=NUM_VIDEOS)
    ap.add_argument("--seed", type=int, default=0)
    cache = cache_dir()
    ap.add_argument("--root", default=str(cache / "synthetic"), help=f"default: {cache / 'synthetic'} (where "
                    "training runs keep it: $PEDSTATE_CACHE, else the user cache directory)")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: one per core from 64 videos)")
    ap.add_argument("--no-progress", action="store_true")
    return generate_and_describe(ap.parse_args(argv))


def generate_and_describe(a: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    out = generate(a.root, num_videos=a.num_videos, seed=a.seed, progress=not a.no_progress, workers=a.workers)
    print(f"dataset: {out}  ({time.perf_counter() - t0:.1f} s)")
    print(format_stats(dataset_stats(out)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
