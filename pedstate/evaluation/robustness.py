"""The robustness report's numbers as a table, a progress line and TensorBoard scalars: each
perturbation's balanced accuracy by group beside the unperturbed one, and the drop (unperturbed
minus perturbed: positive is worse). The labelled pose files are predicted again under each
perturbation through predict's own path (``joined``), the reader's detections changed by
``pedstate.tracks.perturb``.

Example:
    >>> base = with_drops({"overall": {"balanced_accuracy": 0.9}, "c02_front": {"balanced_accuracy": 0.8}}, None)
    >>> hips = with_drops({"overall": {"balanced_accuracy": 0.85}, "c02_front": {"balanced_accuracy": 0.6}}, base)
    >>> hips["c02_front"]["drop"], progress_line("hip_narrow", hips)
    (0.2, 'hip_narrow: balanced accuracy 0.850 (drop 0.050); worst group c02_front 0.600 (drop 0.200)')
    >>> print(robustness_table({"unperturbed": base, "perturbations": {"hip_narrow": hips}}))
    | group | unperturbed | hip_narrow |
    | --- | --- | --- |
    | overall | 0.900 | 0.850 (0.050) |
    | c02_front | 0.800 | 0.600 (0.200) |
"""

from __future__ import annotations

import logging
import math

from pedstate.errors import InputError
from pedstate.evaluation.coverage import LabelledFrames
from pedstate.evaluation.groups import group_scores
from pedstate.evaluation.joined import probabilities
from pedstate.prediction.stream import predict_clips

log = logging.getLogger(__name__)
KEPT = ("frames", "balanced_accuracy", "walking_recall", "standing_recall", "auroc")
CLASSES = ("walking", "standing")


def _number(value):
    return None if value is None or (isinstance(value, float) and math.isnan(value)) else float(value)


def with_drops(scores: dict[str, dict], base: dict[str, dict] | None) -> dict[str, dict]:
    """Per group the kept metrics (None where undefined) and, against ``base``, the drop in
    balanced accuracy (unperturbed - perturbed) and each class's recall change (perturbed -
    unperturbed: which class the change costs), rounded to 1e-12; None where either is undefined."""
    out = {}
    for group, m in scores.items():
        row = {k: _number(m.get(k)) for k in KEPT}
        if base is not None:
            before = base.get(group) or {}
            row["drop"] = _difference(before.get("balanced_accuracy"), row["balanced_accuracy"])
            for name in CLASSES:
                row[f"{name}_recall_change"] = _difference(row[f"{name}_recall"], before.get(f"{name}_recall"))
        out[group] = row
    return out


def _difference(a, b):
    return None if a is None or b is None else round(a - b, 12)


def _cell(value, fmt: str = "{:.3f}") -> str:
    """A number to three decimals; "–" where undefined; never "-0.000".

    >>> _cell(-0.0004), _cell(None), _cell(0.1234)
    ('0.000', '–', '0.123')
    """
    return "–" if value is None else fmt.format(round(value, 3) + 0.0)


def progress_line(name: str, rows: dict[str, dict]) -> str:
    """One perturbation's overall score and its worst group (the largest drop)."""
    overall = rows.get("overall", {})
    line = f"{name}: balanced accuracy {_cell(overall.get('balanced_accuracy'))} (drop {_cell(overall.get('drop'))})"
    groups = [(g, r) for g, r in rows.items() if g != "overall" and r.get("drop") is not None]
    if groups:
        g, r = max(groups, key=lambda gr: gr[1]["drop"])
        line += f"; worst group {g} {_cell(r['balanced_accuracy'])} (drop {_cell(r['drop'])})"
    return line


def robustness_table(report: dict) -> str:
    """Markdown: a row per group (overall first), the unperturbed balanced accuracy, then a column
    per perturbation with cells "score (drop)"."""
    base, perturbed = report["unperturbed"], report["perturbations"]
    lines = ["| group | unperturbed | " + " | ".join(perturbed) + " |", "|" + " --- |" * (2 + len(perturbed))]
    for group, row in base.items():
        cells = [f"{_cell(p.get(group, {}).get('balanced_accuracy'))} ({_cell(p.get(group, {}).get('drop'))})"
                 for p in perturbed.values()]
        lines.append(f"| {group} | {_cell(row['balanced_accuracy'])} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def classes_table(report: dict) -> str:
    """Markdown: a row per group, its unperturbed walking / standing recall, then per perturbation
    each recall's change (perturbed - unperturbed: negative, that class is missed more often).

    >>> base = with_drops({"c02": {"walking_recall": 0.8, "standing_recall": 0.9}}, None)
    >>> long = with_drops({"c02": {"walking_recall": 0.7, "standing_recall": 0.95}}, base)
    >>> print(classes_table({"unperturbed": base, "perturbations": {"limbs_long": long}}))
    | group | unperturbed walking / standing | limbs_long |
    | --- | --- | --- |
    | c02 | 0.800 / 0.900 | -0.100 / +0.050 |
    """
    base, perturbed = report["unperturbed"], report["perturbations"]
    lines = ["| group | unperturbed walking / standing | " + " | ".join(perturbed) + " |",
             "|" + " --- |" * (2 + len(perturbed))]
    for group, row in base.items():
        cells = [" / ".join(_cell(p.get(group, {}).get(f"{c}_recall_change"), "{:+.3f}") for c in CLASSES)
                 for p in perturbed.values()]
        lines.append(f"| {group} | " + " / ".join(_cell(row[f"{c}_recall"]) for c in CLASSES) + " | "
                     + " | ".join(cells) + " |")
    return "\n".join(lines)


def robustness_markdown(report: dict, command: str = "") -> str:
    """``robustness.md``: what the cells are, the table, and which class each change costs."""
    head = ["# Robustness report", "",
            "Balanced accuracy of the labelled frames by group under each perturbation "
            "(`pedstate.tracks.perturb`); in brackets the drop from the unperturbed score "
            "(unperturbed - perturbed: positive is worse). Seed "
            f"{report.get('seed', 0)}, source frame rate {report.get('source_fps', 30):g} fps.", ""]
    if command:
        head += [f"    {command}", ""]
    classes = ["## Which class each change costs", "",
               "Walking and standing recall under each perturbation less their unperturbed values "
               "(negative: that class is missed more often).", ""]
    return "\n".join(head + [robustness_table(report), ""] + classes + [classes_table(report), ""])


def robustness_scalars(report: dict) -> dict[str, float]:
    """``robustness/<perturbation>/<group>/balanced_accuracy`` (and ``.../drop`` and each class's
    recall) for TensorBoard.

    >>> robustness_scalars({"perturbations": {"mirrored": {"overall": {"balanced_accuracy": 0.9, "drop": 0.01}}}})
    {'robustness/mirrored/overall/balanced_accuracy': 0.9, 'robustness/mirrored/overall/drop': 0.01}
    """
    out = {}
    for name, rows in report["perturbations"].items():
        for group, row in rows.items():
            for key in ("balanced_accuracy", "drop", "walking_recall", "standing_recall"):
                if row.get(key) is not None:
                    out[f"robustness/{name}/{group}/{key}"] = float(row[key])
    return out


def perturbation_names(spec) -> list[str]:
    """The names ``perturb=`` asks for (None: none); an unknown one is an InputError."""
    from pedstate.tracks.perturb import names

    try:
        return names(spec if spec is None or isinstance(spec, str) else list(spec))
    except ValueError as err:
        raise InputError("config", "perturb", str(err),
                         "pass perturb=default, perturb=all or perturb=[name,...]") from None


def perturber(change, settings, seed: int = 0, source_fps: float = 30.0):
    """``predict_clips``' ``edit``: a clip's detections changed by the perturbation ``change``
    (its draws from ``seed`` and the clip's name), people without track ids grouped as the
    linker (``settings``' linking) would group them."""
    from pedstate.tracks.linking import link_members
    from pedstate.tracks.perturb import Scene, clip_rng, perturb_detections

    scene = Scene(float(settings.image_width), source_fps)

    def edit(clip: str, detections):
        rng = clip_rng(seed, change.name, clip)
        return perturb_detections(detections, change, rng, scene,
                                  lambda d: link_members(d, settings.min_similarity, settings.max_gap))
    return edit


def perturbed_scores(clips, settings, labels: dict, frames: LabelledFrames, pattern, threshold: float,
                     names: list[str], seed: int = 0, source_fps: float = 30.0) -> dict:
    """metrics.json's "robustness": the labelled frames scored by group under each perturbation of
    ``names``, beside the unperturbed ``frames``, with the drop in balanced accuracy."""
    from pedstate.tracks.perturb import PERTURBATIONS, relabelled

    base = with_drops(group_scores(frames, pattern, threshold), None)
    out = {"seed": seed, "source_fps": source_fps, "unperturbed": base, "perturbations": {}}
    for name in names:
        change = PERTURBATIONS[name]
        edit = perturber(change, settings, seed, source_fps)
        truth = relabelled(labels, change, source_fps)  # frames a change of rate renumbers keep their labels
        predicted = predict_clips(clips, settings, edit, level=logging.DEBUG, note=f"; perturbed: {name}")
        scores = group_scores(LabelledFrames.of(truth, probabilities(predicted)), pattern, threshold)
        out["perturbations"][name] = with_drops(scores, base)
        log.info(progress_line(name, out["perturbations"][name]))
    return out
