"""Progress of long work on stderr, short enough for logs."""

from __future__ import annotations

import sys
import time


def show_progress(done: int, total: int, started: float, what: str = "[jaad] parsed {} annotation files") -> None:
    """One rewritten stderr line on a terminal; a line per quarter otherwise (logs stay short)."""
    tty = sys.stderr.isatty()
    if not tty and done != total and done * 4 // total == (done - 1) * 4 // total:
        return
    msg = f"{what.format(f'{done}/{total}')} ({time.perf_counter() - started:.1f} s)"
    sys.stderr.write(("\r" + msg + ("\n" if done == total else "")) if tty else msg + "\n")
    sys.stderr.flush()
