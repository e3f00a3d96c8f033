"""The evaluation protocol's results as TensorBoard scalars, beside its figures.

Calibration, transition latency, flicker and the slices' metrics are single figures of the
tested network, logged under the subset's prefix (``test/`` for a training run's test) at the
step training ended, so they sit in the same group as the test frame metrics.

Example:
    >>> result = {"ece": 0.06, "transition_latency_frames": {"transitions": 4, "missed": 1, "median": 5.0},
    ...           "flicker": {"predicted_per_100": 1.5, "truth_per_100": 0.2, "frames": 900},
    ...           "slices": {"height": {"<50px": {"frames": 10.0, "auroc": 0.8}}}}
    >>> evaluation_scalars(result)
    {'test/ece': 0.06, 'test/latency_median_frames': 5.0, 'test/latency_missed': 1.0, 'test/flicker_per_100': 1.5, 'test/flicker_truth_per_100': 0.2, 'test/slice_height_<50px/auroc': 0.8}
"""

from __future__ import annotations

from pedstate.metrics.frame_metrics import COUNTS

SLICE_METRICS = ("balanced_accuracy", "walking_recall", "standing_recall", "auroc")


def frame_scalars(metrics: dict, prefix: str = "test") -> dict[str, float]:
    """Frame metrics as ``<prefix>/<name>`` scalars (counts and undefined names left out)."""
    return {f"{prefix}/{k}": float(v) for k, v in metrics.items() if k not in COUNTS}


def evaluation_scalars(result: dict, prefix: str = "test") -> dict[str, float]:
    """The evaluation's figures beyond the frame metrics (``evaluate_predictions``'s dict) as scalars."""
    out = {f"{prefix}/ece": result["ece"]}
    lat = result.get("transition_latency_frames", {})
    for k in ("median", "p90"):
        if k in lat:
            out[f"{prefix}/latency_{k}_frames"] = lat[k]
    if lat.get("transitions"):
        out[f"{prefix}/latency_missed"] = float(lat["missed"])
    flick = result.get("flicker", {})
    if flick.get("frames"):
        out[f"{prefix}/flicker_per_100"] = flick["predicted_per_100"]
        out[f"{prefix}/flicker_truth_per_100"] = flick["truth_per_100"]
    if "hysteresis" in result:
        h = result["hysteresis"]
        out |= {f"{prefix}/hysteresis_{k}": v for k, v in h["metrics"].items() if k in SLICE_METRICS}
        out[f"{prefix}/hysteresis_flicker_per_100"] = h["flicker"]["predicted_per_100"]
    for group, by_name in result.get("slices", {}).items():
        for name, m in by_name.items():
            # the slice's own name (">=200px"), as metrics.json and the slices figure write it
            out |= {f"{prefix}/slice_{group}_{name}/{k}": m[k] for k in SLICE_METRICS if k in m}
    return {k: float(v) for k, v in out.items()}


def summary_writers(targets) -> list:
    """The SummaryWriters of ``targets``: a writer as it is, a Lightning TensorBoard logger's
    ``experiment``; other loggers (CSV) are left out, and every logger off rank 0 (where Lightning
    hands out a stand-in)."""
    from lightning.pytorch.loggers import TensorBoardLogger
    from lightning.pytorch.utilities import rank_zero_only

    out = []
    for t in targets:
        if isinstance(t, TensorBoardLogger):
            if rank_zero_only.rank == 0:
                out.append(t.experiment)
        elif hasattr(t, "add_scalar"):
            out.append(t)
    return out


def log_scalars(writers, scalars: dict[str, float], step: int = 0) -> None:
    for writer in summary_writers(writers):
        for tag, value in scalars.items():
            writer.add_scalar(tag, value, step)
        writer.flush()
