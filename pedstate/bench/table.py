"""The benchmark rows as a terminal reads them: one narrow table per suite.

Each suite's table has the columns its rows fill (or the suite's ``TABLE_COLUMNS``), in the order
the rows give them, ``target`` and ``met`` last; a value the same on every row of the suite (its
thread count, the load average) is said once above the table. The JSON keeps every figure.

Example:
    >>> rows = [{"case": "a", "ms": 1.5, "threads": 1, "target": "< 2 ms", "met": True},
    ...         {"case": "b", "ms": 3.0, "threads": 1}]
    >>> print(suite_table("demo", rows))
    demo (threads 1)
    | case | ms  | target | met |
    | ---- | --- | ------ | --- |
    | a    | 1.5 | < 2 ms | yes |
    | b    | 3   |        |     |
"""

from __future__ import annotations

LAST = ("target", "met")


def fmt(v) -> str:
    if isinstance(v, bool):
        return "yes" if v else "NO"
    if isinstance(v, float):
        return f"{v:,.0f}" if abs(v) >= 1000 else f"{v:.4g}"  # 1,143,009 frames/s, not 1.143e+06
    return str(v)


def suite_table(name: str, rows: list[dict], columns: tuple[str, ...] | None = None,
                notes: dict[str, str] | None = None) -> str:
    """The table; ``notes`` {column: what it means} are printed under it for the columns shown.

    >>> print(suite_table("demo", [{"case": "a", "floor": 0.5}], notes={"floor": "share of the peak", "x": "-"}))
    demo
    | case | floor |
    | ---- | ----- |
    | a    | 0.5   |
    floor: share of the peak
    """
    keys = list(dict.fromkeys(k for r in rows for k in r if k != "suite"))
    shared = {k: rows[0][k] for k in keys if k not in ("case", *LAST) and len(rows) > 1
              and all(k in r and r[k] == rows[0][k] for r in rows)}
    cols = [k for k in (columns or keys) if k in keys and k not in shared and k not in LAST]
    cols += [k for k in LAST if any(k in r for r in rows)]
    cells = [[fmt(r.get(k, "")) for k in cols] for r in rows]
    widths = [max(len(k), *(len(c[i]) for c in cells)) for i, k in enumerate(cols)]
    line = lambda c: "| " + " | ".join(x.ljust(w) for x, w in zip(c, widths)) + " |"  # noqa: E731
    head = name + (f" ({', '.join(f'{k} {fmt(v)}' for k, v in shared.items())})" if shared else "")
    explained = [f"{k}: {v}" for k, v in (notes or {}).items() if k in cols]
    return "\n".join([head, line(cols), line(["-" * w for w in widths]), *map(line, cells), *explained])


def exit_code(rows: list[dict], unavailable: list[str]) -> int:
    """0 when every target measured was met and every suite ran; 1 otherwise.

    >>> exit_code([{"met": True}, {"case": "no target"}], []), exit_code([{"met": False}], [])
    (0, 1)
    >>> exit_code([{"met": True}], ["online"])
    1
    """
    return 0 if not unavailable and all(r.get("met", True) for r in rows) else 1
