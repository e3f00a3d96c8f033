"""predict engine=dask: its settings are checked by key before a cluster starts or a file is
written, and an engine that cannot be reached is said, naming its address."""

from __future__ import annotations

import socket
import sys

import pytest

from pedstate.errors import InputError
from pedstate.prediction.corpus import predict_corpus
from pedstate.prediction.stream import engine_name
from tests.helpers.files import config, people, write_alphapose

pytest.importorskip("distributed")


def dask_config(tmp_path, **engine):
    write_alphapose(tmp_path / "clip.json", people())
    return config("", tmp_path / "clip.json", tmp_path / "preds.csv", backend="numpy",
                  engine={"name": "dask", "workers": 2, "threads_per_worker": 1, "address": None, "timeout": 1,
                          "clips_per_task": 1, **engine})


@pytest.mark.parametrize("key,value", [("workers", 0), ("workers", "two"), ("threads_per_worker", 1.5),
                                       ("clips_per_task", 0)])
def test_a_bad_engine_setting_is_named(tmp_path, key, value):
    with pytest.raises(InputError) as err:
        predict_corpus(dask_config(tmp_path, **{key: value}))
    assert err.value.entry == f"engine.{key}" and repr(value) in err.value.problem
    assert sorted(p.name for p in tmp_path.iterdir()) == ["clip.json"]  # no output, no part directory


def test_an_unknown_engine_is_named(tmp_path):
    with pytest.raises(InputError) as err:
        engine_name(config("", tmp_path, tmp_path / "preds.csv", engine={"name": "spark"}))
    assert err.value.entry == "engine.name" and "spark" in err.value.problem


def test_a_scheduler_that_does_not_answer_is_named(tmp_path):
    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        address = f"tcp://127.0.0.1:{s.getsockname()[1]}"
    with pytest.raises(InputError) as err:
        predict_corpus(dask_config(tmp_path, address=address))
    assert err.value.entry == "engine.address" and err.value.path == address
    assert not (tmp_path / "preds.csv").exists()


def test_without_dask_the_extra_is_named(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # import fails as if not installed
    with pytest.raises(InputError) as err:
        predict_corpus(dask_config(tmp_path))
    assert err.value.entry == "engine" and "pedstate[corpus]" in err.value.fix
