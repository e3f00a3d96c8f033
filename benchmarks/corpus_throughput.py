"""Throughput of a corpus predict: one process against 1 and 2 local Dask workers, alternated.

    OMP_NUM_THREADS=1 python benchmarks/corpus_throughput.py ../shared/realdev/clips --repeats 5

Runs ``python -m pedstate.predict input=<clips> engine=...`` as a user would, ``--repeats``
times per engine in turn (so drifting load hits each alike), and reads each run's own
throughput line (the clips' wall time, after the model is loaded: in the one process, and on
every worker). Prints one line per run and the medians; every run's output must be the same
CSV as the first one-process run's. Also gives each command's whole wall time and the CPU time
of its processes (the command and its workers), and the load average before each run.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ENGINES = {"1 process": ["engine=local"], "1 worker": ["engine=dask", "engine.workers=1"],
           "2 workers": ["engine=dask", "engine.workers=2"]}
LINE = re.compile(r"predicted (\d+) clips, (\d+) pedestrian-frames in ([\d.]+) s on .*?: ([\d.]+) clips/s, (\d+) "
                  r"pedestrian-frames/s; CPU time in the clips ([\d.]+) s")


def children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run(clips: Path, out: Path, run_dir: Path, overrides: list[str]) -> dict:
    load, cpu, start = os.getloadavg()[0], children_cpu(), time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "pedstate.predict", f"input={clips}", f"output={out}",
                           f"hydra.run.dir={run_dir}", *overrides], capture_output=True, text=True)
    wall, cpu = time.perf_counter() - start, children_cpu() - cpu
    if proc.returncode:
        raise SystemExit(f"{' '.join(overrides)} failed:\n{proc.stderr[-3000:]}")
    found = LINE.search((run_dir / "predict.log").read_text())
    n_clips, rows, seconds, clips_s, frames_s, clips_cpu = found.groups()
    return {"clips": int(n_clips), "rows": int(rows), "seconds": float(seconds), "clips_per_s": float(clips_s),
            "pedestrian_frames_per_s": float(frames_s), "clips_cpu_s": float(clips_cpu),
            "command_wall_s": round(wall, 2), "command_cpu_s": round(cpu, 2), "load_before": round(load, 2)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("clips", type=Path)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", type=Path, help="write every run and the medians here (JSON)")
    args = parser.parse_args(argv)
    runs = {name: [] for name in ENGINES}
    with tempfile.TemporaryDirectory() as tmp:
        tmp, reference = Path(tmp), None
        for r in range(args.repeats):
            for name, overrides in ENGINES.items():
                out = tmp / f"{name.replace(' ', '_')}_{r}.csv"
                row = run(args.clips.resolve(), out, tmp / f"run_{name.replace(' ', '_')}_{r}", overrides)
                reference = reference or out.read_bytes()
                row["same_csv"] = out.read_bytes() == reference
                runs[name].append(row)
                print(f"{name:9s} run {r}: " + ", ".join(f"{k} {v}" for k, v in row.items()), flush=True)
    medians = {name: {k: statistics.median(row[k] for row in rows) for k in rows[0] if k != "same_csv"}
               for name, rows in runs.items()}
    print("medians:")
    for name, m in medians.items():
        print(f"  {name:9s}: {m['clips_per_s']:.1f} clips/s, {m['pedestrian_frames_per_s']:.0f} pedestrian-frames/s "
              f"({m['seconds']:.2f} s for {m['clips']:.0f} clips, {m['clips_cpu_s']:.2f} s CPU in them); "
              f"command {m['command_wall_s']:.1f} s wall, {m['command_cpu_s']:.1f} s CPU; load before {m['load_before']:.2f}")
    same = all(row["same_csv"] for rows in runs.values() for row in rows)
    print("every run wrote the same CSV" if same else "RUNS DIFFER")
    if args.out:
        args.out.write_text(json.dumps({"meta": {"threads": os.environ.get("OMP_NUM_THREADS"), "cpus": os.cpu_count(),
                                                 "repeats": args.repeats, "clips": str(args.clips)},
                                        "runs": runs, "medians": medians}, indent=1))
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
