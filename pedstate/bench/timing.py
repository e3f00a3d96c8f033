"""Repeated timing: medians of wall-clock and of this thread's CPU time.

On a shared machine other processes steal the cores: wall time then measures the
neighbours as much as the code, while this thread's CPU time (``time.thread_time``)
measures what the code costs on one core. Suites report both and say which a target uses.

Example:
    >>> t = timed(lambda: sum(range(1000)), repeats=3)
    >>> sorted(t), t["wall_s"] > 0
    (['cpu_s', 'wall_s'], True)
"""

from __future__ import annotations

import os
import time

import numpy as np


def timed(fn, repeats: int = 5, warmup: int = 1) -> dict[str, float]:
    for _ in range(warmup):
        fn()
    wall, cpu = [], []
    for _ in range(repeats):
        w, c = time.perf_counter(), time.thread_time()
        fn()
        cpu.append(time.thread_time() - c)
        wall.append(time.perf_counter() - w)
    return {"wall_s": float(np.median(wall)), "cpu_s": float(np.median(cpu))}


def load_average() -> float:
    """1-minute load average (0 where the platform has none): how contended the cores were."""
    return os.getloadavg()[0] if hasattr(os, "getloadavg") else 0.0
