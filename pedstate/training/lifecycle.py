"""A job's outcome on disk (``status.json`` in its run directory), so a sweep's report can
tell finished, failed, diverged and killed jobs apart.

The status is "running" from the job's start; "completed" or "failed" (with the error)
when it ends. A process killed outright (SIGKILL, out of memory) cannot write its end, so
"running" records the process id, its start time and the host: ``read_status`` reports
"died" when that process is gone from this host (on another host it cannot tell). Errors are
recorded and re-raised: a single run still exits non-zero, and Hydra's launchers (basic,
joblib, submitit) run the sweep's other jobs before reporting the failure.
"""

from __future__ import annotations

import functools
import logging
import math
import os
import socket
import time
import traceback
from pathlib import Path

from pedstate.atomic import disk_error
from pedstate.errors import DivergedError, InputError, describe  # describe: status.json's error
from pedstate.rundir import RunDir

log = logging.getLogger(__name__)


# A mean cross-entropy above this (nats per frame: P(true class) < e^-1000 on average) is
# no model, whatever its metrics say.
DIVERGED_LOSS = 1e3


def write_status(out: Path, **fields) -> None:
    """The run's status with the time it was written, whole: a full disk leaves the last whole one."""
    RunDir(out).write_status({**fields, "time": time.strftime("%Y-%m-%dT%H:%M:%S")})


def process_start(pid: int) -> str | None:
    """The process's start time in clock ticks since boot (Linux), or None: with the pid it names
    one process, as pids are reused. None also when no such process exists."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return stat.rsplit(")", 1)[1].split()[19]  # field 22; the name in (...) may hold spaces


def process_alive(pid: int, start: str | None = None) -> bool:
    """Whether process ``pid`` (started at ``start``, as ``process_start`` gives it) still runs here.

    >>> process_alive(os.getpid(), process_start(os.getpid())), process_alive(os.getpid(), "0")
    (True, False)
    """
    if Path("/proc").is_dir():
        now = process_start(pid)
        return now is not None and (start is None or now == start)
    try:
        os.kill(pid, 0)  # no /proc: the pid alone
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def running_fields() -> dict:
    """What "running" records of this process, so that a reader can tell whether it died."""
    pid = os.getpid()
    return {"pid": pid, "pid_start": process_start(pid), "host": socket.gethostname()}


def read_status(out: Path) -> dict | None:
    """The run's status; "running" becomes "died" (with the reason under "error") when the
    process that wrote it is gone from this host."""
    status = RunDir(out).read_status()
    if status is None:
        return None
    pid, host = status.get("pid"), status.get("host")
    if (status.get("status") == "running" and isinstance(pid, int) and host == socket.gethostname()
            and not process_alive(pid, status.get("pid_start"))):
        status["status"] = "died"
        status["error"] = (f"process {pid} on {host} ended without recording its end (killed: SIGKILL, "
                           f"out of memory, a power cut); status.json last written {status.get('time')}")
    return status


def check_finite(out: Path) -> None:
    """Raise DivergedError if the run's metrics.json holds a non-finite or absurd validation loss."""
    run = RunDir(out)
    metrics = run.read_metrics()
    if metrics is None:
        return
    loss = metrics.get("val", {}).get("loss")
    if loss is not None and not (math.isfinite(loss) and loss < DIVERGED_LOSS):
        raise DivergedError(f"training diverged: val/loss is {loss} (see {run.metrics}); "
                            "lower optimizer.lr or check the features for outliers")


def launching_process() -> bool:
    """False in the processes that DDP launchers start beside rank 0 (the variables Lightning reads)."""
    return all(os.environ.get(k, "0") == "0" for k in ("RANK", "LOCAL_RANK", "SLURM_PROCID"))


def check_not_running(out: Path) -> None:
    """Refuse a directory whose run still trains on this host; say so when its last run died."""
    previous = read_status(out) or {}
    if previous.get("status") == "running" and previous.get("host") == socket.gethostname():
        raise InputError(RunDir(out).status, "status", f"process {previous['pid']} is still training in this run "
                         "directory", f"wait for it to end, or stop it (kill {previous['pid']}) and resume then")
    if previous.get("status") == "died":
        log.warning("%s: %s", out, previous["error"])


def recorded(task):
    """Decorate a task ``f(cfg, ...)`` whose run directory is ``cfg.paths.output_dir``."""

    @functools.wraps(task)
    def wrapper(cfg, *args, **kwargs):
        out = Path(cfg.paths.output_dir)
        if launching_process():  # under DDP the other ranks start while rank 0 runs, by design
            check_not_running(out)  # a resumed run's directory: its last process must be gone
        started = time.time()
        write_status(out, status="running", **running_fields())
        try:
            result = task(cfg, *args, **kwargs)
            check_finite(out)
        except BaseException as err:  # KeyboardInterrupt and SystemExit are failures too
            # a full or failing disk, wherever the run wrote (checkpoints, logs, figures): one message
            disk = disk_error(err, None, "run directory", f"free space on its disk, then continue with "
                              f"python -m pedstate.train resume={out}")
            try:
                write_status(out, status="failed", error=describe(disk or err),
                             traceback=traceback.format_exc(limit=8), seconds=round(time.time() - started, 2))
            except (OSError, InputError) as status_err:  # a full disk (DiskError): the error still reaches the user
                log.warning("%s could not be written: %s", RunDir(out).status, status_err)
            if disk is not None:
                raise disk from None
            raise
        write_status(out, status="completed", objective=result, seconds=round(time.time() - started, 2))
        return result

    return wrapper
