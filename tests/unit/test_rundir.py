"""A run directory's files written whole through one helper (``pedstate.atomic``): the cache
entries and checkpoints flushed to disk before their rename, a full disk one DiskError that
leaves the earlier file as it was, and directories published whole."""

from __future__ import annotations

import errno
import json
import os

import numpy as np
import pytest

from pedstate.atomic import publish_dir, replacing
from pedstate.cache import ArrayCache
from pedstate.errors import DiskError, InputError
from pedstate.rundir import RunDir


def test_each_file_is_flushed_to_disk_before_its_rename(tmp_path, monkeypatch):
    seen, real = [], os.fsync  # what the directory holds at each flush

    def fsync(fd):
        seen.append(sorted(p.name for p in tmp_path.iterdir()))
        real(fd)

    monkeypatch.setattr(os, "fsync", fsync)
    with replacing(tmp_path / "a", tmp_path / "b", fsync=True) as temps:
        for tmp in temps:
            tmp.write_text("x")
    assert seen == [sorted(t.name for t in temps)] * 2  # both flushed, neither renamed yet
    with replacing(tmp_path / "c") as (tmp,):  # off by default: a metrics.json needs no flush
        tmp.write_text("x")
    assert len(seen) == 2 and sorted(p.name for p in tmp_path.iterdir()) == ["a", "b", "c"]


def test_a_cache_entry_on_a_full_disk_keeps_the_earlier_one_and_leaves_no_tmp(tmp_path, monkeypatch):
    cache = ArrayCache(tmp_path)
    cache.save("k", {"a": np.arange(3)})
    before = cache.path("k").read_bytes()

    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(DiskError) as err:
        cache.save("k", {"a": np.arange(1000)})
    assert err.value.path == str(cache.path("k")) and err.value.entry == "cache" and "PEDSTATE_CACHE" in err.value.fix
    assert cache.path("k").read_bytes() == before and [p.name for p in tmp_path.iterdir()] == ["k.npz"]


def test_an_error_that_is_not_the_disks_passes_as_it_is_where_asked(tmp_path):
    with pytest.raises(PermissionError), replacing(tmp_path / "x", only_disk=True) as (tmp,):
        raise PermissionError(errno.EACCES, "Permission denied", str(tmp))
    with pytest.raises(InputError, match="cannot be written"), replacing(tmp_path / "x") as (tmp,):
        raise PermissionError(errno.EACCES, "Permission denied", str(tmp))
    assert list(tmp_path.iterdir()) == []


def test_a_damaged_copy_is_renamed_aside_and_replaced(tmp_path):
    whole = lambda d: (d / "DONE").is_file()  # noqa: E731
    (tmp_path / "entry").mkdir()
    (tmp_path / "entry" / "half").write_text("damaged")
    (tmp_path / "new").mkdir()
    (tmp_path / "new" / "DONE").write_text("new")
    assert publish_dir(tmp_path / "new", tmp_path / "entry", whole) == tmp_path / "entry"
    assert sorted(p.name for p in (tmp_path / "entry").iterdir()) == ["DONE"]
    assert [p.name for p in tmp_path.iterdir()] == ["entry"]  # the damaged copy gone, no trash left


def test_a_run_directory_written_and_read_back(tmp_path):
    run = RunDir(tmp_path / "run")
    run.write_config("seed: 3\n")
    run.write_metrics({"val": {"loss": 0.5}})
    run.write_status({"status": "completed"})
    assert run.config.read_text() == "seed: 3\n" and run.read_metrics() == {"val": {"loss": 0.5}}
    assert json.loads(run.status.read_text()) == {"status": "completed"}
    assert sorted(p.name for p in run.path.iterdir()) == ["config.yaml", "metrics.json", "status.json"]


def test_a_diverged_runs_checkpoints_are_set_aside(tmp_path):
    run = RunDir(tmp_path)
    assert run.set_checkpoints_aside() is None  # none written
    run.checkpoints.mkdir()
    run.last_checkpoint.write_bytes(b"weights")
    run.diverged_checkpoints.mkdir()  # an earlier divergence's: replaced
    assert run.set_checkpoints_aside() == tmp_path / "checkpoints.diverged"
    assert not run.checkpoints.exists() and (run.diverged_checkpoints / "last.ckpt").read_bytes() == b"weights"
