"""Start-up: the wall time of fresh processes, started as a user starts them.

- ``python -m pedstate.predict`` with an exported model (``model.onnx`` + ``.json`` + ``.npz``)
  on one generated 100-frame clip, as users run it (``backend=auto``: the frame graph in ONNX
  Runtime, no torch, no numba): the first run on a machine (an empty cache) and later runs; the
  target, <= 1.5 s of CPU for the first run, is on CPU time, which neighbours on a shared machine
  do not inflate;
- the same with ``backend=fast`` (the compiled kernels: built and written to the cache on the
  first run, loaded from it later) and ``backend=numpy``, for comparison;
- ``python -m pedstate.train --help``.

The model is a real one: a one-epoch run on 10 generated videos, exported; the clip is the first
100 frames of one of those videos. Each process gets a fresh ``PEDSTATE_CACHE`` (no
``NUMBA_CACHE_DIR``) and the caller's thread settings. Wall time includes the interpreter's
start and every import; the child's CPU time (user + system) is beside it, as on a shared
machine the neighbours inflate wall time.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from pedstate.bench.timing import load_average
from pedstate.tracks.detections import frame_number

CLIP_FRAMES = 100


def run_timed(cmd: list[str], cwd: Path, env: dict) -> dict[str, float]:
    """Wall and CPU seconds of one child process, which must succeed."""
    before, t = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    wall, after = time.perf_counter() - t, resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
    cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    return {"wall_s": wall, "cpu_s": cpu}


def first_frames(video: Path, frames: int = CLIP_FRAMES) -> list[dict]:
    """The AlphaPose detections of the video's first ``frames`` frames."""
    return [d for d in json.loads(video.read_text()) if frame_number(d["image_id"], video, "") < frames]


def exported_model(work: Path, env: dict) -> tuple[Path, Path]:
    """Train for one epoch on 10 generated videos, export; (model.onnx, the 100-frame clip)."""
    py = sys.executable
    run_timed([py, "-m", "pedstate.train", "data.num_videos=10", "trainer.max_epochs=1", "test=false", "plots=false",
               "trainer.enable_progress_bar=false", "hydra.run.dir=run"], work, env)
    run_timed([py, "-m", "pedstate.export", "ckpt_path=run/checkpoints/last.ckpt", "output=model/model.onnx",
               "hydra.run.dir=export"], work, env)
    videos = sorted(Path(env["PEDSTATE_CACHE"]).glob("synthetic/*/poses/alphapose/*.json"))
    clip = max((first_frames(v) for v in videos), key=len)  # the busiest start
    (work / "clip.json").write_text(json.dumps(clip))
    return work / "model" / "model.onnx", work / "clip.json"


def run(quick: bool = False) -> list[dict]:
    later_runs = 3 if quick else 5
    load = load_average()
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "PEDSTATE_CACHE")}
        model, clip = exported_model(work, {**env, "PEDSTATE_CACHE": str(work / "train-cache")})
        env["PEDSTATE_CACHE"] = str(work / "cache")  # empty: this machine's first prediction
        predict = [sys.executable, "-m", "pedstate.predict", f"ckpt_path={model}", f"input={clip}",
                   "output=preds.csv", "hydra.run.dir=predict"]
        first = run_timed(predict, work, env)
        later = [run_timed(predict, work, env) for _ in range(later_runs)]
        fast_first = run_timed([*predict, "backend=fast"], work, env)  # the graph's runs left the kernel cache empty
        fast = [run_timed([*predict, "backend=fast"], work, env) for _ in range(later_runs)]
        numpy = [run_timed([*predict, "backend=numpy"], work, env) for _ in range(later_runs)]
        helps = [run_timed([sys.executable, "-m", "pedstate.train", "--help"], work, env) for _ in range(later_runs)]
        rows_out = sum(1 for _ in open(work / "preds.csv")) - 1

    def median(runs: list[dict]) -> dict:
        return {k: round(float(np.median([r[k] for r in runs])), 2) for k in ("wall_s", "cpu_s")}

    later_m = median(later)
    return [
        {"case": f"predict (frame graph), first run on the machine (empty cache), {CLIP_FRAMES}-frame clip "
                 f"({rows_out} rows)", **median([first]), "load": round(load, 2), "target": "<= 1.5 s CPU",
         "met": first["cpu_s"] <= 1.5},
        {"case": f"predict (frame graph), later runs, median of {later_runs}", **later_m,
         "target": "<= 1.5 s CPU", "met": later_m["cpu_s"] <= 1.5},
        {"case": "predict backend=fast, first run (compiles the kernels)", **median([fast_first])},
        {"case": f"predict backend=fast, later runs (kernels cached), median of {later_runs}", **median(fast)},
        {"case": f"predict backend=numpy, median of {later_runs}", **median(numpy)},
        {"case": f"train --help, median of {later_runs}", **median(helps)},
    ]
