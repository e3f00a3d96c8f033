"""What an evaluation of labelled pose files (``files``) leaves: its log lines, the group and
robustness tables, plots and TensorBoard events, the worst clips' sheets, and metrics.json
(whole or not at all)."""

from __future__ import annotations

import logging
from pathlib import Path

from pedstate.evaluation.groups import group_table
from pedstate.evaluation.protocol import write_plots
from pedstate.metrics.format import format_metric
from pedstate.metrics.track_metrics import TrackPrediction
from pedstate.rundir import write_text
from pedstate.view.worst import evaluation_worst

log = logging.getLogger(__name__)



def log_result(result: dict, group_by: str | None) -> None:
    """The metrics, by position in the track and by clip group, as log lines."""
    m, c, base = result["metrics"], result["coverage"], result["majority_baseline"]
    log.info("%d labelled frames, %d predicted (%d without a prediction, counted wrong): balanced accuracy %s "
             "(majority baseline, %s: %s), walking recall %s, standing recall %s, AUROC %s", c["labelled"],
             c["predicted"], c["missing"], format_metric(m, "balanced_accuracy"), result["majority_class"],
             format_metric(base, "balanced_accuracy"), format_metric(m, "walking_recall"),
             format_metric(m, "standing_recall"), format_metric(m, "auroc"))
    log.info("by position in the track (frames since its first): %s", "; ".join(
        f"{name}: walking recall {format_metric(row, 'walking_recall')}, "
        f"standing recall {format_metric(row, 'standing_recall')}"
        for name, row in result["track_start"].items()))
    groups = result.get("groups", {}).get("rows")
    if groups:
        log.info("by clip group (group_by=%s):\n%s", group_by, group_table(groups))


def figures(job, preds: list[TrackPrediction], result: dict) -> list[str]:
    """The plots (and their TensorBoard images) and the scalars in ``<run>/tensorboard``: ``test/``
    the frame metrics, ``test_group/`` per group, ``robustness/`` per perturbation."""
    from lightning.pytorch.loggers import TensorBoardLogger

    out, threshold = job.run.path, job.threshold
    groups, robustness = result.get("groups", {}).get("rows"), result.get("robustness")
    tb = TensorBoardLogger(save_dir=str(out), name="tensorboard", version="", default_hp_metric=False)
    paths = write_plots(preds, result, job.run.plots, [tb], timelines=job.timelines)
    if groups and paths:
        from pedstate.evaluation import plots

        fig = plots.groups_figure({n: g["metrics"] for n, g in groups.items()}, job.group_by, threshold)
        paths.append(str(plots.save(fig, job.run.plots / "groups.png")))
        tb.experiment.add_figure("test/groups", fig, close=False)
    scalars = {f"test/{k}": v for k, v in result["metrics"].items() if isinstance(v, float)}
    scalars |= {f"test_group/{n}/{k}": g["metrics"][k] for n, g in (groups or {}).items()
                for k in ("balanced_accuracy", "walking_recall", "standing_recall", "auroc") if k in g["metrics"]}
    if robustness:
        from pedstate.evaluation.robustness import robustness_scalars

        scalars |= robustness_scalars(robustness)
        if paths:  # matplotlib is there
            from pedstate.evaluation import plots

            fig = plots.robustness_figure(robustness)
            paths.append(str(plots.save(fig, job.run.plots / "robustness.png")))
            tb.experiment.add_figure("robustness/drops", fig, close=False)
            fig = plots.robustness_classes_figure(robustness)
            paths.append(str(plots.save(fig, job.run.plots / "robustness_classes.png")))
            tb.experiment.add_figure("robustness/classes", fig, close=False)
    tb.log_metrics(scalars, step=0)
    tb.finalize("success")
    return paths


def report(job, preds: list[TrackPrediction], views: dict, result: dict) -> None:
    """Log the result; the figures (``job.plots``), the worst clips of ``views`` ({clip: the
    viewer's tracks}), robustness.md and metrics.json in ``job.run``."""
    log_result(result, job.group_by)
    robustness = result.get("robustness")
    if robustness:
        from pedstate.evaluation.robustness import robustness_table

        log.info("robustness (balanced accuracy, in brackets the drop from unperturbed; positive is worse):\n%s",
                 robustness_table(robustness))
    paths = figures(job, preds, result) if job.plots else None
    result["worst_clips"] = evaluation_worst(job.worst, job.run.path, views)
    if paths is not None:
        result["plots"] = paths
    if robustness:
        from pedstate.evaluation.robustness import robustness_markdown

        write_text(job.run.path / "robustness.md", robustness_markdown(robustness))
    job.run.write_metrics({"checkpoint": str(Path(job.predict.ckpt_path).resolve()),
                           "input": str(job.input.resolve()), "labels": str(job.labels.resolve()), **result})
    log.info("metrics: %s; predictions: %s", job.run.metrics, job.run.predictions)
