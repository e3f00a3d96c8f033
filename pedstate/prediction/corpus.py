"""A corpus of clips predicted on Dask workers: ``python -m pedstate.predict input=<dir>
output=preds.csv engine=dask [engine.workers=4 | engine.address=tcp://<scheduler>:8786]``.

A task is a few clips (``engine.clips_per_task``). Each worker builds the online estimator once (per thread) and runs
``stream.predict_clip`` on the clips it is given, exactly as ``engine=local`` does in one
process; the rows come back here and each clip is kept as a part file as soon as it arrives
(``parts.PartStore``). When every clip is done the parts are joined, in clip order, into the
output, so the CSV is the one ``engine=local`` writes, byte for byte.

A clip that fails (unreadable, or its worker lost more often than Dask's
``distributed.scheduler.allowed-failures``) does not stop the others: the run finishes them,
then stops with an error naming the failed clip, and the finished clips stay in the part
directory, so the same command run again predicts only what is missing. Dask itself re-runs a
task whose worker died on another worker. Workers must see the input and the model at the same
paths as this process (a shared file system); only this process writes the output.
"""

from __future__ import annotations

import csv
import io
import logging
import threading
import time
import traceback
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from pedstate.errors import InputError
from pedstate.prediction.parts import PartStore
from pedstate.prediction.settings import PredictSettings
from pedstate.prediction.stream import HEADER, estimator, predict_clip, prepare, throughput

log = logging.getLogger(__name__)
# predict's config less what only this process reads: a worker gets every setting of the model,
# the reading and linking and the state rule, including any added later.
NOT_SENT = ("engine", "input", "output", "task_name", "defaults", "hydra")
INSTALL = 'pip install "pedstate[corpus]" (Dask distributed)'


@dataclass
class ClipResult:
    """What a worker sends back for one clip: its rows as CSV text, or the error."""

    text: str = ""
    rows: int = 0
    account: str = ""
    error: str = ""
    trace: str = ""
    cpu_s: float = 0.0  # the worker thread's CPU time on the clip


def worker_settings(cfg: DictConfig) -> dict:
    """The part of predict's config a worker reads, with the model's path made absolute."""
    settings = {k: v for k, v in OmegaConf.to_container(cfg, resolve=True).items() if k not in NOT_SENT}
    if settings["ckpt_path"]:
        settings["ckpt_path"] = str(Path(settings["ckpt_path"]).resolve())
    return settings


_local = threading.local()


def worker_estimator(settings: dict):
    """(``PredictSettings``, the estimator) for ``settings``, built once per worker thread (the
    estimator keeps per-track state)."""
    cache = _local.__dict__.setdefault("estimators", {})
    key = repr(sorted(settings.items()))
    if key not in cache:
        cache.clear()  # one model at a time
        checked = PredictSettings.of(OmegaConf.create(settings))
        cache[key] = checked, estimator(checked)
    return cache[key]


def warm(settings: dict) -> str:
    """Imports and the model loaded on a worker before the clock starts (as ``engine=local``
    loads its model before its first clip); the error as text where that fails."""
    try:
        worker_estimator(settings)
    except Exception as err:  # noqa: BLE001
        return f"{type(err).__name__}: {err}"
    return ""


def run_clips(settings: dict, clips: list[tuple[int, str, str, str]]) -> list[tuple[int, ClipResult]]:
    """A worker's task: the rows of a few clips ((index, name, format, path) each)."""
    return [(i, run_clip(settings, clip, fmt, path)) for i, clip, fmt, path in clips]


def run_clip(settings: dict, clip: str, fmt: str, path: str) -> ClipResult:
    """One clip's rows. Errors come back as text (an exception of pedstate's own need not
    unpickle on the client), with the traceback for the log."""
    cpu = time.thread_time()
    try:
        checked, est = worker_estimator(settings)
        prediction = predict_clip(est, clip, fmt, Path(path), checked)
        rows = prediction.rows()
    except Exception as err:  # noqa: BLE001 (any failure is reported against its clip)
        return ClipResult(error=f"{type(err).__name__}: {err}", trace=traceback.format_exc())
    buf = io.StringIO(newline="")
    csv.writer(buf).writerows(rows)
    return ClipResult(buf.getvalue(), len(rows), prediction.account(), cpu_s=time.thread_time() - cpu)


def check_engine(engine, keys) -> None:
    for key in keys:
        value = engine.get(key)
        if type(value) is not int or value < 1:
            raise InputError("config", f"engine.{key}", f"must be a whole number >= 1, got {value!r}",
                             f"e.g. engine.{key}=2")


@contextmanager
def dask_client(engine):
    """A Dask client: on the scheduler at ``engine.address``, or on a local cluster of
    ``engine.workers`` processes started here and closed on leaving."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise InputError("config", "engine", "engine=dask needs Dask distributed, which is not installed",
                         INSTALL) from None
    local = () if engine.get("address") else ("workers", "threads_per_worker")
    check_engine(engine, (*local, "clips_per_task"))
    quiet = logging.getLogger("distributed")
    level, _ = quiet.level, quiet.setLevel(logging.WARNING)  # Dask's own INFO lines would outnumber ours
    try:
        with connect(engine, Client, LocalCluster) as (client, where):
            yield client, where
    finally:
        quiet.setLevel(level)


@contextmanager
def connect(engine, Client, LocalCluster):
    if engine.get("address"):
        try:
            client = Client(engine.address, timeout=engine.get("timeout", 30))
        except (OSError, TimeoutError) as err:
            raise InputError(engine.address, "engine.address", f"no Dask scheduler answers ({err})",
                             "start one (dask scheduler; dask worker <address> on each machine) or leave "
                             "engine.address unset for a local cluster") from None
        with client:
            yield client, f"{len(client.scheduler_info()['workers'])} workers of {engine.address}"
        return
    # processes: each worker its own interpreter (the estimators are not shared); no dashboard
    # (a fixed port would clash between runs on one machine).
    with LocalCluster(n_workers=engine.workers, threads_per_worker=engine.threads_per_worker, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        yield client, f"{engine.workers} local worker{'s' if engine.workers > 1 else ''}"


def predict_corpus(cfg: DictConfig) -> int:
    """Write ``cfg.output`` for every clip under ``cfg.input``, the clips predicted on Dask
    workers (``cfg.engine``); the same rows as ``stream.predict_files``. Returns the rows written."""
    clips, out, _ = prepare(cfg)
    settings = worker_settings(cfg)
    with dask_client(cfg.engine) as (client, where):
        from dask.distributed import as_completed

        store = PartStore(out, settings, clips)
        todo = store.missing()
        if len(todo) < len(clips):
            log.info("%d of %d clips already finished by an earlier run (%s): predicting the other %d",
                     len(clips) - len(todo), len(clips), store.dir, len(todo))
        failed, n_rows, done, cpu_s = [], 0, len(clips) - len(todo), 0.0
        log.info("predicting %d clips on %s", len(todo), where)
        workers = list(client.scheduler_info()["workers"])
        if not workers:
            log.warning("the scheduler has no workers yet: the clips wait for the first to join")
        for worker, error in zip(workers, client.gather([client.submit(warm, settings, workers=[w], pure=False)
                                                         for w in workers])):
            if error:
                raise InputError(settings["ckpt_path"] or "the shipped model", f"worker {worker}",
                                 f"cannot load the model: {error}", "install pedstate on every worker, and let "
                                 "each see the model and the inputs at the paths this machine uses")
        started = time.perf_counter()
        # A few clips per task: a task's round trip through the scheduler costs about as much as a
        # short clip (docs/scaling.md).
        size = cfg.engine.clips_per_task
        tasks = [(i, *clips[i][:2], str(clips[i][2])) for i in todo]
        batches = [tasks[k : k + size] for k in range(0, len(tasks), size)]
        futures = {client.submit(run_clips, settings, batch, pure=False): batch for batch in batches}
        for future in as_completed(futures):
            batch = futures.pop(future)
            try:
                results = future.result()
            except Exception as err:  # noqa: BLE001 (the task never returned: e.g. Dask's KilledWorker)
                results = [(i, ClipResult(error=f"{type(err).__name__}: {err}")) for i, *_ in batch]
            future.release()
            for i, result in results:
                clip, fmt, path = clips[i]
                if result.error:
                    failed.append((clip, path, result.error))
                    log.error("clip %s (%s) failed: %s%s", clip, path, result.error,
                              f"\n{result.trace}" if result.trace and not result.error.startswith("InputError") else "")
                    continue
                store.write(i, result.text)
                done, n_rows, cpu_s = done + 1, n_rows + result.rows, cpu_s + result.cpu_s
                log.info("[%d/%d] %s (%s): %s", done, len(clips), clip, fmt, result.account)
        seconds = time.perf_counter() - started
    if failed:
        clip, path, error = failed[0]
        others = f"; {len(failed) - 1} other clip(s) failed too, each named in the log" if len(failed) > 1 else ""
        raise InputError(path, f"clip {clip}", f"{error}{others}",
                         f"fix or remove it and run the same command again: the {done} finished clips are kept in "
                         f"{store.dir} and are not predicted again")
    log.info("%s", throughput(len(todo), n_rows, seconds, where, cpu_s))  # cpu_s: the workers' threads
    n_rows = store.join(HEADER)
    log.info("wrote %d rows to %s", n_rows, out)
    return n_rows
