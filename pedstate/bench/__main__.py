"""Run every benchmark suite, print a table per suite, write the figures to JSON.

Exit code 0 when every target measured was met and every suite ran, 1 otherwise."""

from __future__ import annotations

import argparse
import importlib
import os
import platform
import sys
import time
from pathlib import Path

from pedstate.atomic import writable
from pedstate.bench import SUITES
from pedstate.bench.table import exit_code, suite_table
from pedstate.bench.timing import load_average
from pedstate.cli import command
from pedstate.rundir import write_json


@command("bench", hydra=False)  # an --out that cannot be written: one line, exit code 2
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m pedstate.bench", description=__doc__)
    ap.add_argument("--quick", action="store_true", help="small sizes, finishes in under a minute")
    ap.add_argument("--only", nargs="*", choices=SUITES, help="run only these suites")
    ap.add_argument("--out", default="benchmarks/results.json", help="where to write the figures")
    args = ap.parse_args(argv)
    writable(Path(args.out), "--out")  # an --out that cannot be written is said before the suites run
    rows, unavailable, started = [], {}, time.time()
    for name in args.only or SUITES:
        try:
            suite = importlib.import_module(f"pedstate.bench.{name}")
        except ImportError as err:  # e.g. numba (the deploy extra) missing: the others still run
            unavailable[name] = str(err)
            print(f"[bench] suite {name!r} unavailable: {err}", file=sys.stderr)
            continue
        print(f"[bench] {name} ...", file=sys.stderr, flush=True)
        ran = [{"suite": name, **r} for r in suite.run(args.quick)]
        print(suite_table(name, ran, getattr(suite, "TABLE_COLUMNS", None), getattr(suite, "TABLE_NOTES", None))
              + "\n", flush=True)
        rows += ran
    out = Path(args.out)
    meta = {"quick": args.quick, "seconds": round(time.time() - started, 1), "python": platform.python_version(),
            "cpus": os.cpu_count(), "machine": platform.machine(), "unavailable": unavailable}
    write_json(out, {"meta": meta, "rows": rows}, "--out")  # whole, then renamed: never half a results file
    print(f"[bench] figures written to {out}", file=sys.stderr)
    missed = [r["case"] for r in rows if r.get("met") is False]
    if missed or unavailable:
        # a missed target on a shared machine is often its load: say what it was
        print(f"[bench] targets missed: {missed or 'none'}; suites not run: {list(unavailable) or 'none'}; "
              f"load average now {load_average():.2f} on {os.cpu_count()} cores (rows measured under load: "
              f"compare them with a run on a quiet machine)", file=sys.stderr)
    return exit_code(rows, list(unavailable))


if __name__ == "__main__":
    sys.exit(main())
