"""The benchmark's terminal output and exit code (the measurements themselves: python -m pedstate.bench)."""

from __future__ import annotations

import importlib

from pedstate.bench.online import target
from pedstate.bench.table import exit_code, suite_table

bench_main = importlib.import_module("pedstate.bench.__main__")


def test_each_suite_prints_a_narrow_table_of_its_own_columns():
    rows = [{"suite": "online", "case": "api fast N=1", "us_per_call": 21.1, "calls_per_s": 47393.0,
             "threads": "torch 1", "target": "<= 26.1 us", "met": True},
            {"suite": "online", "case": "api numpy N=1", "us_per_call": 181.8, "calls_per_s": 5500.0,
             "threads": "torch 1"}]
    out = suite_table("online", rows, ("case", "us_per_call"))
    head, columns, _, fast, numpy = out.splitlines()
    assert head == "online (threads torch 1)"  # the same on every row: said once
    assert [c.strip() for c in columns.strip("|").split("|")] == ["case", "us_per_call", "target", "met"]
    assert "calls_per_s" not in out and "47,393" not in out  # in the JSON, not the table
    assert fast.rstrip(" |").endswith("yes") and "<= 26.1 us" in fast and "<=" not in numpy
    assert max(map(len, out.splitlines())) < 80


def test_online_targets_sit_on_the_fast_backends_rows_only():
    for backend in ("numpy", "onnx", "torch"):
        for n in (1, 16, 256, 4096):
            assert target(backend, n, {"us_per_call": 1e9, "us_per_ped_step": 1e9}, 130.0) == {}
    assert target("fast", 4096, {"us_per_ped_step": 0.69}, 130.0)["met"] is True
    assert target("fast", 1, {"us_per_call": 30.0}, 130.0)["met"] is False
    assert target("fast", 16, {"us_per_call": 1e9, "us_per_ped_step": 1e9}, 130.0) == {}


def test_exit_code_is_true_to_the_targets_and_the_suites_that_ran(monkeypatch, tmp_path, capsys):
    assert exit_code([{"case": "a", "met": True}, {"case": "b"}], []) == 0
    assert exit_code([{"case": "a", "met": False}], []) == 1
    monkeypatch.setenv("PEDSTATE_JAAD", str(tmp_path / "no_jaad"))  # the data suite then skips at once
    monkeypatch.setattr(bench_main, "SUITES", ("data", "no_such_suite"))
    code = bench_main.main(["--quick", "--out", str(tmp_path / "r.json")])
    assert code == 1 and "no_such_suite" in capsys.readouterr().err  # a suite that could not run is no pass
    assert (tmp_path / "r.json").is_file()
