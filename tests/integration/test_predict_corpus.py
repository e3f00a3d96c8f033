"""`predict engine=dask`: a corpus of clips on a local 2-worker Dask cluster gives the CSV of one
process, byte for byte; a clip that fails is named and the finished ones are kept for the next
run; a worker killed mid-run loses nothing."""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path

import pytest

from pedstate.errors import InputError
from pedstate.prediction.corpus import predict_corpus
from pedstate.prediction.stream import predict_files
from tests.helpers.cli import run_cli
from tests.helpers.files import config, write_alphapose
from tests.helpers.tracks import make_track

distributed = pytest.importorskip("distributed")


def corpus(root: Path, n: int, frames: int = 40) -> Path:
    """``n`` AlphaPose clips of two pedestrians each (walking or standing); every third without
    track ids, so that predict links them."""
    root.mkdir(parents=True, exist_ok=True)
    for k in range(n):
        tracks = {1: make_track(frames, walking=k % 2 == 0, seed=k),
                  2: make_track(frames, walking=k % 3 == 0, seed=100 + k, offset=(1200.0, 320.0))}
        write_alphapose(root / f"clip_{k:03d}.json", tracks, with_ids=k % 3 != 0)
    return root


def settings(poses: Path, out: Path, **engine):
    """predict's config: the shipped model on the NumPy backend (nothing to compile on fresh workers)."""
    return config("", poses, out, backend="numpy", engine={"name": "dask", "workers": 2, "threads_per_worker": 1,
                                                            "address": None, "timeout": 10, "clips_per_task": 2,
                                                            **engine})


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        yield c


def test_two_local_workers_write_the_csv_of_one_process(tmp_path):
    poses = corpus(tmp_path / "poses", 12)
    one = tmp_path / "one.csv"
    n = predict_files(config("", poses, one, backend="numpy"))
    out = tmp_path / "dask.csv"
    proc = run_cli("pedstate.predict", f"input={poses}", f"output={out}", "backend=numpy", "engine=dask",
                   "engine.workers=2", f"hydra.run.dir={tmp_path / 'run'}", cache=tmp_path / "cache")
    assert n == 12 * 2 * 40
    assert out.read_bytes() == one.read_bytes()
    log = (tmp_path / "run" / "predict.log").read_text()
    assert "on 2 local workers" in log and "[12/12]" in log and "pedestrian-frames/s" in log, log
    assert not (tmp_path / ".dask.csv.parts").exists() and proc.returncode == 0


def test_a_failing_clip_is_named_and_the_finished_ones_are_kept(tmp_path, cluster, caplog):
    poses = corpus(tmp_path / "poses", 8)
    good = (poses / "clip_005.json").read_text()
    (poses / "clip_005.json").write_text(good[: len(good) // 2])  # truncated mid-way
    out = tmp_path / "preds.csv"
    cfg = settings(poses, out, address=cluster.scheduler_address)
    with pytest.raises(InputError) as err:
        predict_corpus(cfg)
    assert err.value.entry == "clip clip_005" and err.value.path.endswith("clip_005.json")
    assert "7 finished clips are kept" in str(err.value)
    parts = tmp_path / ".preds.csv.parts"
    assert not out.exists() and len(list(parts.glob("*.csv"))) == 7

    (poses / "clip_005.json").write_text(good)  # fixed: the same command again predicts that clip alone
    caplog.clear()
    with caplog.at_level("INFO"):
        n = predict_corpus(cfg)
    assert "7 of 8 clips already finished" in caplog.text and "predicting 1 clips" in caplog.text
    one = tmp_path / "one.csv"
    assert n == predict_files(config("", poses, one, backend="numpy"))
    assert out.read_bytes() == one.read_bytes() and not parts.exists()


def test_parts_of_other_settings_are_not_reused(tmp_path, cluster, caplog):
    poses = corpus(tmp_path / "poses", 3)
    parts = tmp_path / ".preds.csv.parts"
    parts.mkdir()
    (parts / "run.key").write_text('{"sha256": "another run", "clips": 3}')
    (parts / "0000000-0123456789abcdef.csv").write_text("stale,0,0,0.5,walking\r\n")
    out = tmp_path / "preds.csv"
    with caplog.at_level("INFO"):
        predict_corpus(settings(poses, out, address=cluster.scheduler_address, threshold=0.4))
    assert "starting afresh" in caplog.text and "stale" not in out.read_text()


def test_a_worker_killed_mid_run_loses_nothing(tmp_path, cluster):
    poses = corpus(tmp_path / "poses", 24, frames=300)
    out = tmp_path / "preds.csv"
    parts = tmp_path / ".preds.csv.parts"
    with distributed.Client(cluster) as client:
        pids = list(client.run(os.getpid).values())
    killed = []

    def kill_once_a_clip_is_done():
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not any(parts.glob("*.csv")):
            time.sleep(0.01)
        os.kill(pids[0], signal.SIGKILL)  # the nanny starts a new worker; Dask re-runs its tasks
        killed.append(len(list(parts.glob("*.csv"))))

    killer = threading.Thread(target=kill_once_a_clip_is_done)
    killer.start()
    predict_corpus(settings(poses, out, address=cluster.scheduler_address))
    killer.join()
    one = tmp_path / "one.csv"
    predict_files(config("", poses, one, backend="numpy"))
    assert killed and killed[0] < 24, "the worker was killed after the last clip: nothing was tested"
    assert out.read_bytes() == one.read_bytes()


def test_a_model_the_workers_cannot_load_stops_the_run_naming_the_worker(tmp_path, cluster):
    poses = corpus(tmp_path / "poses", 2)
    cfg = settings(poses, tmp_path / "preds.csv", address=cluster.scheduler_address)
    cfg.ckpt_path = str(tmp_path / "gone" / "last.ckpt")
    with pytest.raises(InputError) as err:
        predict_corpus(cfg)
    assert err.value.entry.startswith("worker tcp://") and "cannot load the model" in err.value.problem
    assert "last.ckpt" in err.value.problem and not (tmp_path / "preds.csv").exists()
