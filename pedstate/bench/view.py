"""The clip viewer (``python -m pedstate.view``): drawing a frame, and a 300-frame clip of 10
tracks written as MP4 (imageio-ffmpeg) and GIF (Pillow), at the default width of 960 pixels.

Drawing is this thread's CPU time; writing a file is wall time and the CPU time of this process
and its children (ffmpeg's own process for MP4): pin the whole run to one core (``taskset -c 0``)
to time it on one core. ``--quick``:
60 frames.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

import numpy as np

from pedstate.bench.timing import load_average, timed

TRACKS, FRAMES = 10, 300
TABLE_COLUMNS = ("case", "frames", "tracks", "ms_per_frame", "seconds", "cpu_s", "load")


def clip(frames: int, tracks: int = TRACKS):
    """``tracks`` stick figures, 180 px tall, crossing a 1920x1080 frame with swinging legs."""
    from pedstate.view.track import TrackView

    rest = np.array([[0, 0], [3, -3], [-3, -3], [7, 0], [-7, 0], [18, 25], [-18, 25], [22, 55], [-22, 55], [24, 80],
                     [-24, 80], [10, 85], [-10, 85], [11, 125], [-11, 125], [12, 165], [-12, 165]], np.float32) * 1.1
    rng = np.random.default_rng(0)
    out = []
    for k in range(tracks):
        t = np.arange(frames)[:, None]
        xy = np.repeat(rest[None], frames, 0)
        swing = 25 * np.sin(2 * np.pi * t[:, 0] / 30 + k)
        for knee, ankle, sign in ((13, 15, 1), (14, 16, -1)):
            xy[:, knee, 0] += sign * swing / 2
            xy[:, ankle, 0] += sign * swing
        xy += (np.array([100 + 170 * k, 300 + 40 * (k % 5)]) + np.c_[2.0 * t, 0 * t])[:, None]
        kp = np.concatenate([xy, np.full((frames, 17, 1), 0.9, np.float32)], -1)
        p = np.clip(0.5 + 0.5 * np.sin(t[:, 0] / 40 + k) + rng.normal(0, 0.05, frames), 0, 1)
        out.append(TrackView(str(k), np.arange(frames), kp, p, p >= 0.5, (p >= 0.5).astype(np.int8)))
    return out


def run(quick: bool = False) -> list[dict]:
    try:
        from pedstate.view.clip import write_clip
        from pedstate.view.render import ClipRenderer
    except ImportError as err:
        return [{"case": "view", "note": f"skipped: {err} (pip install 'pedstate[view]')"}]
    frames = 60 if quick else FRAMES
    tracks = clip(frames)
    renderer = ClipRenderer(tracks, width=960, crop=False)
    draw = timed(lambda: [renderer.frame(f) for f in range(0, frames, 10)], repeats=3)
    rows = [{"case": "draw a frame (scene + timeline), CPU", "frames": frames, "tracks": TRACKS,
             "ms_per_frame": round(draw["cpu_s"] / len(range(0, frames, 10)) * 1000, 1), "load": load_average()}]
    with tempfile.TemporaryDirectory() as d:
        for suffix in ("mp4", "gif"):
            start, cpu = time.perf_counter(), os.times()
            write_clip(tracks, "bench", Path(d) / f"clip.{suffix}", None, width=960, crop=False)
            seconds, after = time.perf_counter() - start, os.times()
            # CPU of this process and of its children (ffmpeg), all threads
            cpu_s = sum(after[i] - cpu[i] for i in range(4))
            row = {"case": f"write {suffix}", "frames": frames, "tracks": TRACKS, "seconds": round(seconds, 2),
                   "cpu_s": round(cpu_s, 2), "ms_per_frame": round(seconds / frames * 1000, 1), "load": load_average()}
            if suffix == "mp4":
                # CPU, not wall: on a shared machine wall time measures the neighbours
                row |= {"target": "< 0.1 s CPU a frame", "met": cpu_s < frames / 10}
            rows.append(row)
    return rows
