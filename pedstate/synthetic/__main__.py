"""CLI: python -m pedstate.synthetic [--num-videos N] [--seed S] [--root DIR] [--workers W]

Generates (or reuses) the synthetic dataset and prints its statistics.
"""

import argparse
import sys
import time

from pedstate.synthetic import dataset_stats, format_stats, generate


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m pedstate.synthetic", description=__doc__)
    ap.add_argument("--num-videos", type=int, default=60)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--root", default=".cache/pedstate/synthetic")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: one per core from 64 videos)")
    ap.add_argument("--no-progress", action="store_true")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    out = generate(a.root, num_videos=a.num_videos, seed=a.seed, progress=not a.no_progress, workers=a.workers)
    print(f"dataset: {out}  ({time.perf_counter() - t0:.1f} s)")
    print(format_stats(dataset_stats(out)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
