"""The few lines a finished run ends with (train.log, the console and TensorBoard's ``summary`` text).

Example:
    >>> print(run_summary({"best_epoch": 3, "epochs": 5, "best_val": {"balanced_accuracy": 0.91},
    ...                    "test": {"balanced_accuracy": 0.9, "macro_f1": 0.85, "frames": 1200.0},
    ...                    "majority_baseline": {"balanced_accuracy": 0.5, "macro_f1": 0.46},
    ...                    "tested_checkpoint": "run/checkpoints/best-epoch003.ckpt"}, 75.0))
    best epoch 3 of 5: val balanced accuracy 0.910
    test (1,200 frames, checkpoint run/checkpoints/best-epoch003.ckpt): balanced accuracy 0.900, macro F1 0.850; majority baseline 0.500, 0.460
    wall time 1 min 15 s
"""

from __future__ import annotations

from pedstate.metrics.format import NOT_AVAILABLE, format_metric


def duration(seconds: float) -> str:
    """Seconds as a person reads them.

    >>> duration(3.2), duration(150)
    ('3.2 s', '2 min 30 s')
    """
    if seconds < 60:
        return f"{seconds:.1f} s"
    return f"{int(seconds // 60)} min {int(round(seconds % 60))} s"


def run_summary(metrics: dict, seconds: float, objective: str = "val/balanced_accuracy") -> str:
    """Best epoch and its validation objective, the test result beside the majority baseline, the
    checkpoint tested, the wall time."""
    name = objective.removeprefix("val/")
    best = metrics.get("best_val", {})
    epoch = metrics.get("best_epoch")
    lines = [f"best epoch {NOT_AVAILABLE if epoch is None else epoch} of {metrics.get('epochs', '?')}: "
             f"val {name.replace('_', ' ')} {format_metric(best, name)}"]
    test, base = metrics.get("test"), metrics.get("majority_baseline", {})
    if test:
        (ba, f1), (base_ba, base_f1) = ([format_metric(m, k) for k in ("balanced_accuracy", "macro_f1")]
                                        for m in (test, base))
        lines.append(f"test ({int(test.get('frames', 0)):,} frames, checkpoint {metrics.get('tested_checkpoint')}): "
                     f"balanced accuracy {ba}, macro F1 {f1}; majority baseline {base_ba}, {base_f1}")
    else:
        lines.append("test: not run (test=false)")
    lines.append(f"wall time {duration(seconds)}")
    return "\n".join(lines)
