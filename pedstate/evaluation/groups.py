"""Labelled frames by clip group: ``group_by``, a regular expression searched in each clip name
(its first group, else the whole match), gives every metric per group, e.g. realdev's camera
views with ``group_by='_(c\\d\\d_[a-z_]+)$'``.

Example:
    >>> from pedstate.evaluation.coverage import LabelledFrames
    >>> labels = {("p_c00_side", "1", 0): 1, ("p_c02_front", "1", 0): 0}
    >>> frames = LabelledFrames.of(labels, {("p_c00_side", "1", 0): 0.9})
    >>> rows = group_rows(frames, re.compile(r"_(c\\d\\d_[a-z]+)$"), 0.5)
    >>> {g: (r["coverage"]["predicted"], r["metrics"]["accuracy"]) for g, r in rows.items()}
    {'c00_side': (1, 1.0), 'c02_front': (0, 0.0)}
"""

from __future__ import annotations

import re
from collections import defaultdict

from pedstate.evaluation.coverage import LabelledFrames
from pedstate.tracks.labels import Key

NO_GROUP = "(no match)"
OVERALL = "overall"  # the robustness report's row of all labelled frames


def group_of(pattern: re.Pattern, clip: str) -> str:
    """The clip's group: the pattern's first group, else its whole match, else NO_GROUP.

    >>> group_of(re.compile(r"_(c\\d\\d_[a-z_]+)$"), "cmu_02_01_c02_front")
    'c02_front'
    """
    m = pattern.search(clip)
    return NO_GROUP if m is None else (m.group(1) if m.re.groups and m.group(1) is not None else m.group(0))


def group_indices(pattern: re.Pattern, keys: list[Key]) -> dict[str, list[int]]:
    """{group: positions in ``keys`` of its labelled frames}, groups sorted by name."""
    by_group = defaultdict(list)
    for i, (clip, _, _) in enumerate(keys):
        by_group[group_of(pattern, clip)].append(i)
    return dict(sorted(by_group.items()))


def group_rows(frames: LabelledFrames, pattern: re.Pattern, threshold: float) -> dict[str, dict]:
    """metrics.json's ``groups.rows``: per group its metrics, coverage and number of clips."""
    rows = {}
    for name, idx in group_indices(pattern, frames.keys).items():
        group = frames.subset(idx)
        rows[name] = {"metrics": group.scored(threshold), "coverage": group.coverage(),
                      "clips": len({clip for clip, _, _ in group.keys})}
    return rows


def group_scores(frames: LabelledFrames, pattern: re.Pattern | None, threshold: float) -> dict[str, dict]:
    """{"overall" and each group: the metrics} of the labelled frames (the robustness report's rows)."""
    rows = {OVERALL: frames.scored(threshold)}
    if pattern is not None:
        rows |= {name: frames.subset(idx).scored(threshold)
                 for name, idx in group_indices(pattern, frames.keys).items()}
    return rows


def group_table(groups: dict[str, dict]) -> str:
    """The per-group metrics as a Markdown table."""
    cols = (("balanced_accuracy", "balanced acc."), ("walking_recall", "walking recall"),
            ("standing_recall", "standing recall"), ("auroc", "AUROC"), ("accuracy", "accuracy"))
    lines = ["| group | frames | walking | standing | predicted | " + " | ".join(c for _, c in cols) + " |",
             "|" + " --- |" * (5 + len(cols))]
    for name, g in groups.items():
        m, c = g["metrics"], g["coverage"]
        cells = [f"{m[k]:.3f}" if k in m else "–" for k, _ in cols]
        walking = int(round(m["frames"] * m["walking_fraction"]))
        lines.append(f"| {name} | {c['labelled']} | {walking} | {c['labelled'] - walking} | {c['fraction']:.1%} | "
                     + " | ".join(cells) + " |")
    return "\n".join(lines)
