"""CLI: python -m pedstate.synthetic [--num-videos N] [--seed S] [--root DIR] [--workers W] [--compare JAAD]

Generates (or reuses) the synthetic dataset and prints its statistics; by default the one a
default training run uses (conf/data/default.yaml, under the same cache). --compare also prints
its box dynamics beside those of a JAAD tree's train and val videos (pedstate.compare).
"""

import argparse
import sys
import time

from pedstate.cli import command
from pedstate.locations import cache_dir
from pedstate.synthetic import NUM_VIDEOS, dataset_stats, format_stats, generate


@command("synthetic", hydra=False)  # a wrong --compare path: one line, exit code 2
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m pedstate.synthetic", description=__doc__)
    ap.add_argument("--num-videos", type=int, default=NUM_VIDEOS)
    ap.add_argument("--seed", type=int, default=0)
    cache = cache_dir()
    ap.add_argument("--root", default=str(cache / "synthetic"), help=f"default: {cache / 'synthetic'} (where "
                    "training runs keep it: $PEDSTATE_CACHE, else the user cache directory)")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: one per core from 64 videos)")
    ap.add_argument("--no-progress", action="store_true")
    ap.add_argument("--compare", metavar="JAAD", help="a JAAD checkout: print box dynamics beside its train+val")
    ap.add_argument("--jaad-split", default="high_visibility", help="the split_ids/ of --compare to read")
    return generate_and_describe(ap.parse_args(argv))


def generate_and_describe(a: argparse.Namespace) -> int:
    cache = cache_dir()
    t0 = time.perf_counter()
    out = generate(a.root, num_videos=a.num_videos, seed=a.seed, progress=not a.no_progress, workers=a.workers)
    print(f"dataset: {out}  ({time.perf_counter() - t0:.1f} s)")
    print(format_stats(dataset_stats(out)))
    if a.compare:
        from pedstate.compare import compare_with_jaad

        print(f"\n{compare_with_jaad(out, a.compare, a.jaad_split, cache)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
