"""`python -m pedstate.bench`: a suite that cannot be imported fails the run, it is not skipped."""

from __future__ import annotations

import importlib
import json

from pedstate.bench import __main__ as bench


def test_a_suite_that_fails_to_import_makes_the_bench_exit_non_zero(tmp_path, monkeypatch, capsys):
    real = importlib.import_module

    def without_numba(name, *args):
        if name == "pedstate.bench.online":
            raise ModuleNotFoundError("No module named 'numba'")
        return real(name, *args)

    monkeypatch.setattr(bench.importlib, "import_module", without_numba)
    out = tmp_path / "results.json"
    assert bench.main(["--quick", "--only", "online", "--out", str(out)]) == 1
    assert "suites not run: ['online']" in capsys.readouterr().err
    assert json.loads(out.read_text())["meta"]["unavailable"] == {"online": "No module named 'numba'"}
    assert not list(tmp_path.glob(".*.tmp"))
