"""How a score reads in a log line or a summary: three decimals, or "n/a" where it is undefined
(a class missing from the frames leaves it out of the metrics, or it was never computed).

Example:
    >>> m = {"balanced_accuracy": 0.93712, "auroc": None}
    >>> format_metric(m, "balanced_accuracy"), format_metric(m, "auroc"), format_metric(m, "macro_f1")
    ('0.937', 'n/a', 'n/a')
"""

from __future__ import annotations

NOT_AVAILABLE = "n/a"


def format_metric(metrics: dict, key: str) -> str:
    """``metrics[key]`` to three decimals; ``NOT_AVAILABLE`` where it is missing or None."""
    value = metrics.get(key)
    return NOT_AVAILABLE if value is None else f"{value:.3f}"
