"""Seeded, cached, atomic generation of the synthetic JAAD-shaped dataset.

The output directory is named by a hash of every generation parameter (seed, size, the knobs in
DEFAULTS, GENERATOR_VERSION and a digest of the generator's source), so a changed parameter or
generator gets a fresh directory and an unchanged one is reused. Videos are written into a
private temporary directory which is renamed into place in one step, with the DONE marker as its
last file, so a crashed or concurrent run never leaves a half-written dataset under the final name.
Every video draws from its own SeedSequence child (seed, video index): the output does not
depend on the order videos are generated in.
"""

from __future__ import annotations

import functools
import hashlib
import json
import logging
import math
import os
import shutil
import sys
import threading
import zlib
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from pedstate.atomic import publish_dir
from pedstate.errors import InputError
from pedstate.synthetic import behaviour, filmed, scene, writer

log = logging.getLogger(__name__)
GENERATOR_VERSION = "12"  # bump whenever the output changes: it is part of the cache key
# The generator's own code (this package and the motion library's readers): an edit that changes
# the output without a version bump still gets a fresh directory rather than a stale cache.
SOURCE_PACKAGES = ("synthetic", "motion")
NUM_VIDEOS = 960  # the embedded default (conf/data/default.yaml, tested equal)
DEFAULTS = {
    "fps": 30.0,
    "width": 1920,
    "height": 1080,
    "min_frames": 300,
    "max_frames": 600,
    "pedestrians_per_video": 3.5,
    "bystanders_per_video": 0.4,
    "false_positives": 3.0,
    "transition_fraction": 0.26,
    "standing_fraction": 0.08,
    "short_track_fraction": 0.15,
    "noise_scale": 1.0,
}


# Real motion (pedstate.synthetic.filmed): the share of pedestrians filmed from the motion library
# and the library directory (None: the shipped one). Part of the key only when the share is above
# 0, with the library's digest, so the procedural default keeps its key.
MOTION = {"library_fraction": 0.0, "motion_library": None}
# Walkers' step width (``behaviour.STEP_WIDTHS``): "narrow" (the default: as people walk at their
# preferred speed, library walkers as recorded) or "drawn" (from the standers' range, so how far
# apart the feet are says nothing of the class). Part of the key only when not the default.
STEP_WIDTH = behaviour.NARROW
# The share of videos filmed from a parked car (``camera.sample_camera``): 0 by default, where the
# car drives, slows and stops as in JAAD; part of the key only when above 0.
PARKED_FRACTION = 0.0
EXTRA = ("step_width", "parked_fraction")


def resolve_params(num_videos: int, seed: int, params: dict) -> dict:
    unknown = set(params) - set(DEFAULTS) - set(MOTION) - set(EXTRA)
    if unknown:
        raise TypeError(f"unknown synthetic parameters: {sorted(unknown)}; "
                        f"known: {sorted(DEFAULTS) + sorted(MOTION) + list(EXTRA)}")
    p = {**DEFAULTS, **{k: v for k, v in params.items() if k in DEFAULTS}}
    p.update(num_videos=int(num_videos), seed=int(seed), version=GENERATOR_VERSION, source=source_digest())
    # 1 and 1.0 are one dataset
    p["noise_scale"] = _number(params, "noise_scale", DEFAULTS["noise_scale"], lambda v: 0.0 < v < math.inf,
                               "a positive number", "1.5 (the pose estimator's localisation error x 1.5)")
    step_width = params.get("step_width") or STEP_WIDTH
    if step_width not in behaviour.STEP_WIDTHS:
        raise InputError("config", "data", f"step_width must be one of {list(behaviour.STEP_WIDTHS)}, "
                         f"got {step_width!r}", "e.g. data.step_width=drawn")
    if step_width != STEP_WIDTH:
        p["step_width"] = step_width
    parked = _fraction(params, "parked_fraction", PARKED_FRACTION, 0.5)
    if parked > 0:
        p["parked_fraction"] = parked
    fraction = _fraction(params, "library_fraction", MOTION["library_fraction"], 0.8)
    if fraction > 0:
        lib = params.get("motion_library") or None
        lib = str(Path(lib).resolve()) if lib else None
        p.update(library_fraction=fraction, motion_library=lib, motion_digest=filmed.library(lib).digest)
    return p


def _fraction(params: dict, name: str, default: float, example: float) -> float:
    return _number({name: params.get(name) or default}, name, default, lambda v: 0.0 <= v <= 1.0, "in [0, 1]",
                   str(example))


def _number(params: dict, name: str, default: float, ok, rule: str, example: str) -> float:
    """``params[name]`` (``default`` where absent) as a float; an InputError naming the key where
    it is no number or ``ok`` refuses it (NaN never passes a comparison)."""
    given = params.get(name, default)
    try:
        value = float(given)
    except (TypeError, ValueError):
        value = math.nan
    if not ok(value):
        raise InputError("config", "data", f"{name} must be {rule}, got {given!r}", f"e.g. data.{name}={example}")
    return value


@functools.cache
def source_digest(root: Path = Path(__file__).resolve().parents[1]) -> str:
    """SHA-1 (12 hex digits) of the generator's Python files under the package root, by name and content."""
    h = hashlib.sha1()
    for f in sorted(q for pkg in SOURCE_PACKAGES for q in (root / pkg).rglob("*.py")):
        h.update(f"{f.relative_to(root).as_posix()}\n".encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:12]


def dataset_key(p: dict) -> str:
    blob = json.dumps(p, sort_keys=True, default=float)
    return hashlib.sha1(blob.encode()).hexdigest()[:12]


def _progress(total: int, enabled: bool):
    if not enabled:
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(total=total, desc="synthetic videos", unit="video", file=sys.stderr, leave=False)


def manifest(directory: Path) -> dict[str, list[int]]:
    """Size and CRC-32 of every file under ``directory`` (DONE excluded): what DONE vouches for."""
    out = {}
    for f in sorted(directory.rglob("*")):
        if f.is_file() and f.name != "DONE":
            data = f.read_bytes()
            out[f.relative_to(directory).as_posix()] = [len(data), zlib.crc32(data)]
    return out


def intact(directory: Path) -> bool:
    """DONE is there and every file matches its manifest (a truncated or edited file does not)."""
    try:
        return json.loads((directory / "DONE").read_text())["files"] == manifest(directory)
    except (OSError, ValueError, KeyError, TypeError):
        return False


def _write_video(p: dict, i: int, out: Path) -> None:
    rng = np.random.default_rng(np.random.SeedSequence([p["seed"], i]))
    writer.write_video(scene.simulate_video(rng, f"video_{i + 1:04d}", p, i), out)


def default_workers(num_videos: int) -> int:
    """One process per core (at most 8) for datasets big enough to pay for starting them."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    return 1 if num_videos < 64 else min(cores, 8)


def start_method() -> str:
    """fork where it is safe (Linux, no other Python thread): no re-import of the caller's main
    module, so no ``if __name__ == "__main__"`` guard is needed and no second of start-up is spent
    importing torch per worker; spawn elsewhere. The workers run NumPy only, never OpenMP."""
    return "fork" if sys.platform.startswith("linux") and threading.active_count() == 1 else "spawn"


def write_videos(p: dict, out: Path, workers: int, progress: bool) -> None:
    """Every video of ``p`` into ``out``, by ``workers`` processes, with a progress bar."""
    n = p["num_videos"]
    if workers > 1:
        method = start_method()
        log.info("synthetic: %d videos by %d worker processes (%s)", n, workers, method)
        pool = ProcessPoolExecutor(workers, mp_context=get_context(method))
        try:
            return _show(pool.map(_write_video, [p] * n, range(n), [out] * n, chunksize=4), n, progress)
        except BrokenProcessPool:  # e.g. spawned workers re-running a script with no __main__ guard
            log.warning("synthetic: worker processes failed; writing the videos in this process")
        finally:
            pool.shutdown(cancel_futures=True)
    _show((_write_video(p, i, out) for i in range(n)), n, progress)


def _show(done, n: int, progress: bool) -> None:
    """Run through ``done`` (one item per finished video) with a progress bar or line."""
    bar = _progress(n, progress)
    try:
        for i, _ in enumerate(done):
            if bar is not None:
                bar.update(1)
            elif progress:
                print(f"\rsynthetic: {i + 1}/{n} videos", end="", file=sys.stderr, flush=True)
    finally:
        if bar is not None:
            bar.close()
        elif progress:
            print(file=sys.stderr)


def generate(root: str | Path, *, num_videos: int = NUM_VIDEOS, seed: int = 0, progress: bool = True,
             workers: int | None = None, **params) -> Path:
    """Generate (or reuse) the synthetic dataset under root/<key>/ and return that directory.

    Layout: annotations/video_XXXX.xml, annotations_vehicle/video_XXXX_vehicle.xml,
    split_ids/{default,high_visibility,all_videos}/{train,val,test}.txt,
    poses/alphapose/video_XXXX.json, params.json, DONE.
    ``workers`` processes write the videos (None: ``default_workers``); the files are the same
    byte for byte whatever their number, so it is not part of the key.
    """
    p = resolve_params(num_videos, seed, params)
    root = Path(root)
    final = root / dataset_key(p)
    if (final / "DONE").exists():
        if intact(final):
            return final
        log.warning("%s: files differ from the DONE manifest (damaged or edited); regenerating", final)
    root.mkdir(parents=True, exist_ok=True)
    tmp = root / f".tmp-{final.name}-{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    writer.make_dirs(tmp)
    names = [f"video_{i + 1:04d}" for i in range(p["num_videos"])]
    try:
        write_videos(p, tmp, default_workers(len(names)) if workers is None else max(1, int(workers)), progress)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    writer.write_splits(names, tmp, np.random.default_rng(np.random.SeedSequence([p["seed"], 10**6])))
    (tmp / "params.json").write_text(json.dumps(p, sort_keys=True, indent=1) + "\n")
    done = {"version": GENERATOR_VERSION, "files": manifest(tmp)}
    (tmp / "DONE").write_text(json.dumps(done) + "\n")  # last file; the rename publishes all
    # a copy another process published meanwhile is kept; a damaged one is renamed aside first
    return publish_dir(tmp, final, intact)
