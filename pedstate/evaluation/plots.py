"""Figures of one evaluation (and of an ablation sweep), as PNG files.

matplotlib is optional (the ``plots`` extra) and imported inside the functions; figures
are built as ``matplotlib.figure.Figure`` objects (no pyplot, no global backend), so the
same object can be saved and handed to TensorBoard's ``add_figure``.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # the report draws its bar chart without importing torch
    from pedstate.metrics.track_metrics import TrackPrediction

WALK_COLOR, STAND_COLOR = "#1f77b4", "#d62728"


def _figure(w: float, h: float):
    from matplotlib.figure import Figure

    return Figure(figsize=(w, h), dpi=110, layout="constrained")


def confusion_figure(counts: list[list[int]], title: str = "Confusion matrix (test frames)"):
    fig = _figure(4.4, 3.8)
    ax = fig.add_subplot()
    c = np.asarray(counts, np.float64)
    rates = c / np.maximum(c.sum(1, keepdims=True), 1)  # row-normalised: recall per true class
    im = ax.imshow(rates, cmap="Blues", vmin=0, vmax=1)
    names = ["standing", "walking"]
    for i in range(2):
        for j in range(2):
            ax.text(j, i, f"{rates[i, j]:.1%}\n({int(c[i, j]):,} frames)", ha="center", va="center",
                    color="white" if rates[i, j] > 0.6 else "black", fontsize=9)
    ax.set_xticks([0, 1], [f"predicted\n{n}" for n in names])
    ax.set_yticks([0, 1], [f"true\n{n}" for n in names])
    ax.set_title(title, fontsize=10)
    fig.colorbar(im, ax=ax, label="fraction of the true class", shrink=0.8)
    return fig


def pr_figure(p: np.ndarray, y: np.ndarray, threshold: float = 0.5):
    """Precision-recall for each class as the positive one, with the chance level (its prevalence)
    and the operating point: where the decision threshold puts each class's precision and recall."""
    from pedstate.metrics.frame_metrics import precision_recall

    fig = _figure(5.0, 4.4)
    ax = fig.add_subplot()
    colors = {"walking": WALK_COLOR, "standing": STAND_COLOR}
    for name, c in precision_recall(p, y, threshold).items():
        color = colors[name]
        ax.plot(c["recall"], c["precision"], color=color, label=f"{name} (AP {c['average_precision']:.3f})")
        ax.axhline(c["chance"], color=color, ls=":", lw=1, label=f"{name} chance ({c['chance']:.1%} of frames)")
        op_p, op_r = c["at_threshold"]
        ax.plot(op_r, op_p, "o", color=color, mec="black", ms=7, zorder=5,
                label=f"{name} at threshold: P {op_p:.2f}, R {op_r:.2f}")
    ax.set(xlabel="recall", ylabel="precision", xlim=(0, 1.01), ylim=(0, 1.02))
    ax.set_title(f"Precision-recall, test frames (dots: P(walking) threshold {threshold:g})", fontsize=10)
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncol=2, fontsize=8, frameon=False)
    ax.grid(alpha=0.3)
    return fig


def reliability_figure(p: np.ndarray, y: np.ndarray, ece: float, bins: int = 10):
    from pedstate.metrics.calibration import calibration_bins

    fig = _figure(5.0, 5.4)
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=[3, 1])
    edges, mean_p, frac, n = calibration_bins(np.asarray(p, np.float64), y, bins)
    centres, width = (edges[:-1] + edges[1:]) / 2, edges[1] - edges[0]
    top.bar(centres, np.nan_to_num(frac), width=width * 0.9, color=WALK_COLOR, alpha=0.7,
            label="observed fraction walking")
    top.plot(mean_p, frac, "o", color="black", ms=4, label="bin: mean predicted vs observed")
    top.plot([0, 1], [0, 1], "--", color="gray", label="perfect calibration")
    top.set(ylabel="fraction of frames walking", ylim=(0, 1))
    top.set_title(f"Reliability of P(walking), test frames (ECE {ece:.3f})", fontsize=10)
    fig.legend(*top.get_legend_handles_labels(), loc="outside lower center", ncol=2, fontsize=7, frameon=False)
    share = n / max(n.sum(), 1)  # linear, labelled with counts: a log axis crowded its tick labels
    bars = bottom.bar(centres, share, width=width * 0.9, color="gray")
    bottom.bar_label(bars, [f"{c:,}" if c else "" for c in n], padding=1, fontsize=7)
    bottom.set(xlabel="predicted P(walking)", ylabel="share of frames", xlim=(0, 1), ylim=(0, min(1.0, share.max() * 1.35 + 0.01)))
    bottom.yaxis.set_major_formatter(lambda v, _: f"{v:.0%}")
    return fig


def pick_tracks(preds: list[TrackPrediction], n: int = 6) -> list[TrackPrediction]:
    """Tracks with a ground-truth change first (the interesting ones), then the longest others."""
    def changes(pr):
        lab = pr.labels[pr.labels >= 0]
        return int(np.sum(lab[1:] != lab[:-1]))

    ranked = sorted(preds, key=lambda pr: (changes(pr) == 0, -len(pr.labels)))
    return ranked[:n]


def track_title(pr: TrackPrediction) -> str:
    """A track's panel title: video, pedestrian id, scored frames and where the truth changes.

    >>> from pedstate.metrics.track_metrics import TrackPrediction
    >>> t = TrackPrediction("video_0007/0_7_4b", np.arange(10, 16), np.zeros(6), np.array([0, 0, 1, 1, -1, 1]),
    ...                     None, None)
    >>> track_title(t)
    'video_0007, pedestrian 0_7_4b: 5 frames scored; standing -> walking at frame 12'
    """
    video, _, ped = pr.key.partition("/")
    idx = np.flatnonzero(pr.labels >= 0)
    lab = pr.labels[idx]
    names = {0: "standing", 1: "walking"}
    changes = [f"{names[int(lab[i - 1])]} -> {names[int(lab[i])]} at frame {int(pr.frames[idx[i]])}"
               for i in np.flatnonzero(lab[1:] != lab[:-1]) + 1]
    where = "; " + changes[0] + (f" (+{len(changes) - 1} more)" if len(changes) > 1 else "") \
        if changes else f"; {names[int(lab[0])]} throughout" if len(lab) else ""
    return f"{video}, pedestrian {ped or '?'}: {len(idx)} frames scored{where}"


def timelines_figure(preds: list[TrackPrediction], n: int = 6, threshold: float = 0.5):
    """Per-track P(walking) over frames with the ground truth beneath (like the paper's Figs 5-6)."""
    chosen = pick_tracks(preds, n)
    fig = _figure(6.4, 1.45 * max(len(chosen), 1) + 0.9)
    axes = fig.subplots(max(len(chosen), 1), 1, squeeze=False)[:, 0]
    for ax, pr in zip(axes, chosen):
        f = pr.frames
        for label, color in ((1, WALK_COLOR), (0, STAND_COLOR)):
            ax.fill_between(f, 0, 1, where=pr.labels == label, step="mid", color=color, alpha=0.15, lw=0)
        ax.step(f, np.where(pr.labels >= 0, pr.labels, np.nan), where="mid", color="black", lw=1.2, label="truth")
        ax.plot(f, pr.p_walking, color=WALK_COLOR, lw=1.4, label="P(walking)")
        ax.axhline(threshold, color="gray", ls=":", lw=0.8)
        ax.set(ylim=(-0.08, 1.08), xlim=(f[0], f[-1]), yticks=[0, threshold, 1])
        ax.set_ylabel("P(walking)", fontsize=8)
        ax.tick_params(labelsize=8)
        ax.set_title(track_title(pr), fontsize=8, loc="left")
    axes[-1].set_xlabel("frame", fontsize=9)
    from matplotlib.patches import Patch

    handles = [*axes[0].get_legend_handles_labels()[0], Patch(color=WALK_COLOR, alpha=0.3),
               Patch(color=STAND_COLOR, alpha=0.3)]
    fig.legend(handles, ["truth (1 walking, 0 standing)", "predicted P(walking)", "truth walking", "truth standing"],
               loc="outside lower center", ncol=2, fontsize=8, frameon=False)
    fig.suptitle(f"P(walking) per test track, causal (dotted: threshold {threshold:g}; white: not scored)",
                 fontsize=9)
    return fig


def slices_figure(slices: dict, threshold: float = 0.5):
    """Walking recall, standing recall and AUROC per slice (``evaluate``'s "slices": box height,
    occlusion): where a model can be trusted. A metric a slice leaves undefined has no bar."""
    groups = [(g, v) for g, v in slices.items() if v]
    fig = _figure(5.6, 3.1 * max(1, len(groups)) + 0.6)
    bars = (("walking_recall", "walking recall", WALK_COLOR), ("standing_recall", "standing recall", STAND_COLOR),
            ("auroc", "AUROC", "#555555"))
    for i, (group, by_name) in enumerate(groups):
        ax = fig.add_subplot(len(groups), 1, i + 1, sharey=fig.axes[0] if i else None)
        x = np.arange(len(by_name))
        for j, (key, label, color) in enumerate(bars):
            v = np.array([m.get(key, np.nan) for m in by_name.values()], np.float64)
            b = ax.bar(x + (j - 1) * 0.27, v, 0.27, color=color, label=label)
            ax.bar_label(b, [f"{a:.2f}" if np.isfinite(a) else "" for a in v], padding=1, fontsize=7)
        ticks = [f"{name}\n{int(m['frames'])} frames\n{1 - m['walking_fraction']:.0%} standing"
                 for name, m in by_name.items()]
        ax.set_xticks(x, ticks, fontsize=8)
        ax.set_title(f"by {'box height' if group == 'height' else group.replace('_', ' ')}", fontsize=9)
        ax.set_ylabel("recall / AUROC", fontsize=9)
        ax.set_ylim(0, 1.12)
        ax.grid(axis="y", alpha=0.3)
    if groups:
        fig.legend(*fig.axes[0].get_legend_handles_labels(), loc="outside lower center", ncol=3, fontsize=8,
                   frameon=False)
    fig.suptitle(f"Test frames by slice (threshold {threshold:g})", fontsize=10)
    return fig


def groups_figure(rows: dict[str, dict], pattern: str, threshold: float = 0.5):
    """Balanced accuracy, walking and standing recall and AUROC per clip group (``evaluate
    group_by=``); frames without a prediction count as wrong. No bar where a metric is undefined."""
    fig = _figure(max(6.4, 1.0 * len(rows) + 2.0), 4.4)
    ax = fig.add_subplot()
    bars = (("balanced_accuracy", "balanced accuracy", "#555555"), ("walking_recall", "walking recall", WALK_COLOR),
            ("standing_recall", "standing recall", STAND_COLOR), ("auroc", "AUROC", "#aaaaaa"))
    x, w = np.arange(len(rows)), 0.2
    for j, (key, label, color) in enumerate(bars):
        v = np.array([m.get(key, np.nan) for m in rows.values()], np.float64)
        b = ax.bar(x + (j - 1.5) * w, v, w, color=color, label=label)
        ax.bar_label(b, [f"{a:.2f}" if np.isfinite(a) else "" for a in v], padding=1, fontsize=6)
    ax.set_xticks(x, [f"{name}\n{int(m['frames'])} frames" for name, m in rows.items()], fontsize=7)
    ax.set_ylim(0, 1.08)
    ax.grid(axis="y", alpha=0.3)
    ax.set_title(f"Labelled frames by clip group ({pattern}), threshold {threshold:g};\n"
                 "frames without a prediction count as wrong", fontsize=9)
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncol=4, fontsize=8, frameon=False)
    return fig


def _cell_values(report: dict, key: str) -> np.ndarray:
    """(groups, perturbations) of ``key`` in the report's perturbed rows; NaN where undefined."""
    perturbed = report["perturbations"]
    return np.array([[np.nan if perturbed[p].get(g, {}).get(key) is None else perturbed[p][g][key]
                      for p in perturbed] for g in report["unperturbed"]], np.float64).reshape(
        len(report["unperturbed"]), len(perturbed))


def _heatmap(fig, ax, report: dict, key: str, score: str, cmap: str, label: str):
    """Groups (rows, with their unperturbed ``score``) x perturbations: each cell's ``key`` on a
    diverging scale centred at 0, annotated with it over the perturbed ``score``; blank where undefined."""
    groups, perturbed = list(report["unperturbed"]), list(report["perturbations"])
    values, under = _cell_values(report, key), _cell_values(report, score)
    finite = values[np.isfinite(values)]
    lim = max(0.05, float(np.abs(finite).max()) if len(finite) else 0.0)
    im = ax.imshow(values, cmap=cmap, vmin=-lim, vmax=lim, aspect="auto")
    for i in range(len(groups)):
        for j in range(len(perturbed)):
            if np.isfinite(values[i, j]):
                ax.text(j, i, f"{round(values[i, j], 3) + 0.0:+.3f}\n{under[i, j]:.3f}", ha="center", va="center",
                        fontsize=6.5, color="white" if abs(values[i, j]) > 0.6 * lim else "black")
    base = [report["unperturbed"][g].get(score) for g in groups]
    ax.set_yticks(range(len(groups)), [f"{g} ({'–' if b is None else f'{b:.3f}'})" for g, b in zip(groups, base)],
                  fontsize=7)
    ax.set_xticks(range(len(perturbed)), perturbed, rotation=45, ha="right", fontsize=7)
    fig.colorbar(im, ax=ax, label=label, shrink=0.8)


def robustness_figure(report: dict, title: str = "Robustness: drop in balanced accuracy under each perturbation"):
    """Heatmap of ``labelled``'s "robustness": the drop (unperturbed - perturbed balanced accuracy)
    per group (rows) and perturbation (columns), on a diverging scale centred at 0 (red: worse),
    each cell annotated with the drop and the score; blank where undefined."""
    groups, perturbed = report["unperturbed"], report["perturbations"]
    fig = _figure(max(6.0, 0.85 * len(perturbed) + 2.6), max(3.0, 0.42 * len(groups) + 2.2))
    ax = fig.add_subplot()
    _heatmap(fig, ax, report, "drop", "balanced_accuracy", "RdBu_r", "drop in balanced accuracy")
    ax.set_title(f"{title}\ncells: drop (unperturbed - perturbed, red: worse)\nover the perturbed score; "
                 "rows: group (unperturbed score)", fontsize=8)
    return fig


def robustness_classes_figure(report: dict):
    """Which class each perturbation costs: walking recall (top) and standing recall (bottom)
    under it, less the unperturbed recall, per group and perturbation (red: that class missed
    more often), each cell over the perturbed recall."""
    groups, perturbed = report["unperturbed"], report["perturbations"]
    fig = _figure(max(6.0, 0.85 * len(perturbed) + 2.6), 2 * max(3.0, 0.42 * len(groups) + 1.6))
    for ax, name in zip(fig.subplots(2, 1), ("walking", "standing")):
        _heatmap(fig, ax, report, f"{name}_recall_change", f"{name}_recall", "RdBu", f"change in {name} recall")
        ax.set_title(f"{name} recall under each perturbation less unperturbed (red: {name} missed more often), "
                     f"over the perturbed recall; rows: group (unperturbed {name} recall)", fontsize=8)
    return fig


def bars_figure(rows: list[dict], metric: str, title: str, baseline: float | None = None,
                baseline_name: str = "baseline"):
    """rows: {"name", "mean", "std", "paper" (or None), "n"} per configuration."""
    fig = _figure(max(6.4, 1.1 * len(rows) + 1.5), 4.6)
    ax = fig.add_subplot()
    x = np.arange(len(rows))
    mean = np.array([r["mean"] for r in rows], np.float64)
    std = np.array([r["std"] for r in rows], np.float64)
    paper = np.array([np.nan if r.get("paper") is None else r["paper"] for r in rows], np.float64)
    has_paper = bool(np.isfinite(paper).any())
    w = 0.4 if has_paper else 0.6
    ours = ax.bar(x - (w / 2 if has_paper else 0), mean, w, yerr=std, capsize=3, color=WALK_COLOR,
                  label="this sweep (mean ± std over seeds)")  # NaN std (one seed): no error bar
    ax.bar_label(ours, [f"{m:.3f}" for m in mean], padding=2, fontsize=7)
    if has_paper:
        theirs = ax.bar(x + w / 2, paper, w, color="#999999", label="paper (JAAD)")
        ax.bar_label(theirs, [f"{v:.3f}" if np.isfinite(v) else "" for v in paper], padding=2, fontsize=7)
    if baseline is not None:
        ax.axhline(baseline, color=STAND_COLOR, ls="--", lw=1, label=f"{baseline_name} ({baseline:.3f})")
    values = np.concatenate([mean, paper, [np.nan if baseline is None else baseline]])
    values = values[np.isfinite(values)]
    lo = max(0.0, float(values.min()) - 0.08) if len(values) else 0.0
    ax.set_ylim(lo, 1.0)
    ax.set_xticks(x, [f"{r['name']}\n(n={r['n']})" for r in rows], fontsize=8)
    ax.set_ylabel(f"test {metric.replace('_', ' ')}")
    ax.set_title(f"{title}: test {metric.replace('_', ' ')} (y axis from {lo:.2f})", fontsize=10)
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncol=1, fontsize=8, frameon=False)
    ax.grid(axis="y", alpha=0.3)
    return fig


def save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path
