"""Benchmarks: ``python -m pedstate.bench [--quick] [--only NAME ...] [--out FILE]``.

Each suite is a module here with ``run(quick: bool) -> list[dict]``; a row holds
``suite``, ``case``, measured figures, and optionally ``target`` (text) and ``met`` (bool).
Timings are medians of repeated runs on the threads the suite states.
"""

SUITES = ("features", "training", "data", "online", "startup", "view")
