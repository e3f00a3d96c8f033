"""A job's outcome on disk (``status.json`` in its run directory), so a sweep's report can
tell finished, failed, diverged and killed jobs apart.

The status is "running" from the job's start; "completed" or "failed" (with the error)
when it ends. A job that stays "running" after its sweep ended was killed. Errors are
recorded and re-raised: a single run still exits non-zero, and Hydra's launchers (basic,
joblib, submitit) run the sweep's other jobs before reporting the failure.
"""

from __future__ import annotations

import functools
import json
import math
import os
import time
import traceback
from pathlib import Path

STATUS_FILE = "status.json"


# A mean cross-entropy above this (nats per frame: P(true class) < e^-1000 on average) is
# no model, whatever its metrics say.
DIVERGED_LOSS = 1e3


class DivergedError(RuntimeError):
    """Training ended with a non-finite or absurd validation loss."""


def write_status(out: Path, **fields) -> None:
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / f".{STATUS_FILE}.tmp"
    tmp.write_text(json.dumps({**fields, "time": time.strftime("%Y-%m-%dT%H:%M:%S")}, indent=2))
    tmp.replace(out / STATUS_FILE)  # atomic: a reader never sees half a file


def read_status(out: Path) -> dict | None:
    path = out / STATUS_FILE
    return json.loads(path.read_text()) if path.is_file() else None


def check_finite(out: Path) -> None:
    """Raise DivergedError if the run's metrics.json holds a non-finite or absurd validation loss."""
    path = out / "metrics.json"
    if not path.is_file():
        return
    loss = json.loads(path.read_text()).get("val", {}).get("loss")
    if loss is not None and not (math.isfinite(loss) and loss < DIVERGED_LOSS):
        raise DivergedError(f"training diverged: val/loss is {loss} (see {path}); "
                            "lower optimizer.lr or check the features for outliers")


def describe(err: BaseException) -> str:
    """The error in one line, the root cause first (Hydra wraps errors of instantiated targets).

    >>> try:
    ...     try:
    ...         raise ValueError("model.rnn must be 'gru' or 'lstm'")
    ...     except ValueError as e:
    ...         raise RuntimeError("Error in call to target 'MotionStateNet'") from e
    ... except RuntimeError as e:
    ...     describe(e)
    "ValueError: model.rnn must be 'gru' or 'lstm' (in RuntimeError: Error in call to target 'MotionStateNet')"
    """
    one_line = lambda e: " ".join(f"{type(e).__name__}: {e}".split())  # noqa: E731
    cause = err.__cause__
    return f"{one_line(cause)} (in {one_line(err)})" if cause is not None else one_line(err)


def recorded(task):
    """Decorate a task ``f(cfg, ...)`` whose run directory is ``cfg.paths.output_dir``."""

    @functools.wraps(task)
    def wrapper(cfg, *args, **kwargs):
        out = Path(cfg.paths.output_dir)
        started = time.time()
        write_status(out, status="running", pid=os.getpid())
        try:
            result = task(cfg, *args, **kwargs)
            check_finite(out)
        except BaseException as err:  # KeyboardInterrupt and SystemExit are failures too
            write_status(out, status="failed", error=describe(err),
                         traceback=traceback.format_exc(limit=8), seconds=round(time.time() - started, 2))
            raise
        write_status(out, status="completed", objective=result, seconds=round(time.time() - started, 2))
        return result

    return wrapper
