"""What a run shows in TensorBoard beyond Lightning's scalars.

TIME SERIES groups cards by the tag's first segment, sorted by name, and opens the first two
groups: ``train/`` and ``val/`` (the per-epoch curves, with ``train/epoch`` mapping steps to
epochs). The figures of the tested network, one point each (the best checkpoint's validation
metrics, the test metrics and figures, the calibration), are gathered under ``RESULTS``, named to
sort after them. CUSTOM SCALARS holds train against val on one chart each (``LAYOUT``).

One HPARAMS session per run (TensorBoard's hparams API, ``summary_v2``), named by its run
directory (a multirun job by its sweep's and its own): the composed config's settings, flattened,
with their real type (a bool stays a bool, a list becomes its text), less what compares no runs:
Hydra's ``_target_`` / ``_partial_`` / ``_convert_``, paths, and values the config copies from
another key (``module.net`` is ``${model}``). The command line's overrides, the keys it set, the
seed and the model and optimizer keys come first. The session's metrics are the best checkpoint's
validation figures first, the test figures beside them: the run's own scalar tags, read by the
HPARAMS tab from the scalars, so nothing is logged twice. The session starts before training (a
run that fails or is still training shows with the metrics it has, status unknown) and ends,
succeeded, when the run completes. Beside it, the composed config, the run's summary and its
results as text entries.

Example:
    >>> from omegaconf import OmegaConf
    >>> flat_config(OmegaConf.create({"model": {"_target_": "Net", "rnn": "gru", "dropout": 0.5},
    ...                               "module": {"net": "${model}"}, "paths": {"output_dir": "/runs/1"},
    ...                               "features": {"groups": ["position", "box"], "dynamic": True}}))
    {'model.rnn': 'gru', 'model.dropout': 0.5, 'features.groups': 'position,box', 'features.dynamic': True}
"""

from __future__ import annotations

from pathlib import Path

from lightning.pytorch.loggers import TensorBoardLogger as LightningTensorBoardLogger
from omegaconf import DictConfig, ListConfig, OmegaConf

from pedstate.evaluation.tensorboard import summary_writers
from pedstate.overrides import keys

# The one-point results' group: after train/ and val/ in TensorBoard's order (digits and "/"
# first, then by character), so the curves open on top.
RESULTS = "z_results"
# The HPARAMS tab's metric columns, in this order: what runs are chosen on first, the test beside.
BEST_VAL = ("balanced_accuracy", "standing_recall", "walking_recall", "macro_f1", "auroc", "loss")
TEST = ("balanced_accuracy", "standing_recall", "walking_recall", "macro_f1", "auroc", "accuracy",
        "walking_f1", "standing_average_precision", "loss", "ece")
SESSION_METRICS = (*(f"best_val/{k}" for k in BEST_VAL), "best_val/epoch", *(f"test/{k}" for k in TEST))
# Config keys that differ between every two runs and compare nothing.
NOT_HPARAMS = ("paths.",)
HYDRA_KEYS = ("_target_", "_partial_", "_convert_", "_recursive_", "_args_")
# Keys shown first in HPARAMS after the command line's (a sweep's varying settings).
FIRST = ("seed", "model.", "optimizer.")
# CUSTOM SCALARS: each chart's tags are regular expressions.
LAYOUT = {"train vs val": {
    "loss": ["Multiline", ["^train/loss$", "^val/loss$"]],
    "balanced accuracy": ["Multiline", ["^train/balanced_accuracy$", "^val/balanced_accuracy$"]],
    "walking and standing recall": ["Multiline", ["^(train|val)/(walking|standing)_recall$"]],
}}


def results_tag(tag: str) -> str:
    """Where a one-point figure is logged: ``test/auroc`` -> ``z_results/test/auroc``."""
    return f"{RESULTS}/{tag}"


class TensorBoardLogger(LightningTensorBoardLogger):
    """Lightning's TensorBoard logger, with its ``epoch`` scalar as ``train/epoch`` (beside the
    training and validation curves only: the test comes after the last epoch) and the test
    metrics gathered under ``RESULTS``."""

    _epoch_step = None  # the last step train/epoch was logged at: once per step

    def log_metrics(self, metrics, step=None) -> None:
        curves = any(k.startswith(("train/", "val/")) for k in metrics)
        renamed = {}
        for k, v in metrics.items():
            if k == "epoch":
                if curves and step != self._epoch_step:
                    renamed["train/epoch"], self._epoch_step = v, step
            else:
                renamed[results_tag(k) if k.startswith("test/") else k] = v
        super().log_metrics(renamed, step)


def flat_config(cfg: DictConfig) -> dict[str, bool | int | float | str]:
    """The config's settings as ``{"a.b": value}``: numbers, bools and strings as they are, lists
    joined by commas, None as "null" (the types TensorBoard's hparams accept); without Hydra's
    instantiation keys, ``paths.*``, and copies of other keys and paths: interpolated values, and
    in a config saved resolved (a resumed run's) a group equal to one before it and a text under
    one of ``paths.*``.

    >>> flat_config(OmegaConf.create({"model": {"rnn": "gru"}, "module": {"net": {"rnn": "gru"}},
    ...                               "paths": {"cache_dir": "/c"}, "data": {"cache_dir": "/c/x", "n": 2}}))
    {'model.rnn': 'gru', 'data.n': 2}
    """
    out: dict[str, bool | int | float | str] = {}
    seen: list[DictConfig] = []  # the groups walked so far: a later equal one is a copy
    paths = cfg.get("paths") if not OmegaConf.is_interpolation(cfg, "paths") else None
    roots = tuple(str(v) for v in (paths.values() if isinstance(paths, DictConfig) else ())
                  if isinstance(v, str) and v.startswith("/"))

    def walk(prefix: str, node) -> None:
        for k in node.keys():
            key = f"{prefix}{k}"
            if str(k) in HYDRA_KEYS or key.startswith(NOT_HPARAMS) or OmegaConf.is_interpolation(node, k):
                continue
            value = node[k]
            if isinstance(value, DictConfig):
                if any(value == v for v in seen):
                    continue  # module.net: the model group again
                seen.append(value)
                walk(key + ".", value)
                continue
            if isinstance(value, ListConfig):
                value = ",".join(str(v) for v in OmegaConf.to_container(value, resolve=True))
            if isinstance(value, str) and roots and value.startswith(roots):
                continue  # a path under the run or cache directory
            out[key] = "null" if value is None else value if isinstance(value, (bool, int, float, str)) else str(value)

    walk("", cfg)
    return out


def session_name(run_dir: str | Path) -> str:
    """The HPARAMS row's name: the run directory's name, a multirun job's as ``<sweep>/<job>``.

    >>> session_name("outputs/train/runs/2026-12-12_01-50-36_4242"), session_name("multiruns/2026-12-12_02-00-00_7/3")
    ('2026-12-12_01-50-36_4242', '2026-12-12_02-00-00_7/3')
    """
    run_dir = Path(run_dir)
    return f"{run_dir.parent.name}/{run_dir.name}" if run_dir.name.isdigit() else run_dir.name


def overridden(key: str, names) -> bool:
    """Whether one of ``names``, the keys the command line's overrides set (``overrides.keys``),
    sets ``key`` (``a.b=1`` sets a.b; a group choice such as ``features=no_angle`` sets every key
    under features).

    >>> overridden("model.dropout", keys(["model.dropout=0.2"])), overridden("features.groups", keys(["features=box"]))
    (True, True)
    >>> overridden("model.rnn", keys(["model.dropout=0.2", "seed=1"]))
    False
    """
    return any(key == n or key.startswith(n + ".") for n in names)


def column_order(key: str, names) -> int:
    """Where a key's HPARAMS column goes: the overrides, the keys they set (``names``), the seed,
    the model's and optimizer's keys, then the rest (in config order: the sort is stable)."""
    if key == "overrides":
        return 0
    if overridden(key, names):
        return 1
    return 2 + next((i for i, p in enumerate(FIRST) if key == p or (p.endswith(".") and key.startswith(p))), len(FIRST))


def start_session(loggers, cfg: DictConfig, overrides=(), name: str | None = None) -> dict:
    """Open the run's HPARAMS session (its row named ``name``, e.g. ``session_name(run_dir)``),
    write the composed config as the text entry ``config`` and the CUSTOM SCALARS layout.

    The keys the command line set (a sweep's varying settings) are marked as differing, which the
    HPARAMS tab shows first. Returns the hyperparameters."""
    from pedstate.training.hparams import add_summary, experiment_summary, session_start_summary

    names = keys(overrides)  # parsed once: Hydra's parser takes ~2 ms a call, and there are ~150 keys
    params = flat_config(cfg) | {"overrides": " ".join(overrides) or "(none)"}
    params = dict(sorted(params.items(), key=lambda kv: column_order(kv[0], names)))
    experiment = experiment_summary(params, [k for k in params if k == "overrides" or overridden(k, names)],
                                    metrics={results_tag(m): m for m in SESSION_METRICS})
    for lg in loggers:
        if isinstance(lg, LightningTensorBoardLogger):
            lg.log_hyperparams(params)  # hparams.yaml holds the same keys (no summary: no metrics given)
    for writer in summary_writers(loggers):
        add_summary(writer, experiment)
        add_summary(writer, session_start_summary(params, name))
        writer.add_text("config", "```yaml\n" + OmegaConf.to_yaml(cfg, resolve=True) + "```", 0)
        writer.add_custom_scalars(LAYOUT)
        writer.flush()
    return params


def result_scalars(metrics: dict) -> dict[str, float]:
    """The run's one-point figures that ``end_session`` logs: the best checkpoint's validation
    metrics and epoch, and the calibration (``RESULTS``-prefixed tags).

    >>> result_scalars({"best_epoch": 3, "best_val": {"auroc": 0.9, "frames": 10.0},
    ...                 "calibration": {"temperature": 1.4, "ece_before": 0.1, "ece_after": 0.05,
    ...                                 "test": {"ece_before": 0.12, "ece_after": 0.06}}})
    {'z_results/best_val/auroc': 0.9, 'z_results/best_val/epoch': 3.0, 'z_results/calibration/temperature': 1.4, 'z_results/calibration/val_ece_before': 0.1, 'z_results/calibration/val_ece_after': 0.05, 'z_results/calibration/test_ece_before': 0.12, 'z_results/calibration/test_ece_after': 0.06}
    """
    out = {f"best_val/{k}": v for k, v in metrics.get("best_val", {}).items() if isinstance(v, float) and k in BEST_VAL}
    if metrics.get("best_epoch") is not None:
        out["best_val/epoch"] = float(metrics["best_epoch"])
    cal = metrics.get("calibration") or {}
    if "temperature" in cal:
        out["calibration/temperature"] = cal["temperature"]
        for subset, m in (("val", cal), *((k, v) for k, v in cal.items() if isinstance(v, dict))):
            out |= {f"calibration/{subset}_{k}": m[k] for k in ("ece_before", "ece_after") if k in m}
    return {results_tag(k): float(v) for k, v in out.items()}


def results_table(scalars: dict[str, float]) -> str:
    """The one-point figures as one markdown table (TEXT ``results``): read at a glance, where a
    chart of one point shows little.

    >>> print(results_table({"z_results/test/auroc": 0.91234, "z_results/best_val/epoch": 4.0}))
    | figure | value |
    | --- | --- |
    | best_val/epoch | 4 |
    | test/auroc | 0.9123 |
    """
    rows = [f"| {k.removeprefix(RESULTS + '/')} | {v:.4g} |" for k, v in sorted(scalars.items())]
    return "\n".join(["| figure | value |", "| --- | --- |", *rows])


def end_session(loggers, metrics: dict, step: int, summary: str) -> None:
    """Log the best checkpoint's validation metrics and the calibration as ``RESULTS`` scalars,
    the summary and every one-point figure as text entries ``summary`` and ``results``, and close
    the HPARAMS session as succeeded."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    from pedstate.training.hparams import add_summary, session_end_summary

    scalars = result_scalars(metrics)
    end = session_end_summary()
    for writer in summary_writers(loggers):
        for k, v in scalars.items():
            writer.add_scalar(k, v, step)
        writer.flush()
        # the test figures were logged by Lightning and the evaluation: read them back, as shown
        ea = EventAccumulator(writer.log_dir, size_guidance={"scalars": 0}).Reload()
        logged = {t: ea.Scalars(t)[-1].value for t in ea.Tags()["scalars"] if t.startswith(RESULTS + "/")}
        writer.add_text("results", results_table(logged | scalars), step)
        writer.add_text("summary", summary, step)
        add_summary(writer, end, step)
        writer.flush()
