"""Evaluation on any labelled pose files:
``python -m pedstate.evaluate ckpt_path=... input=<pose files> labels=<CSV> [group_by=<regex>]``.

The clips are read, linked and streamed exactly as ``python -m pedstate.predict`` does (its own
functions: the same causal predictions, written to ``predictions.csv`` in predict's format), then
scored against a ``clip,track,frame,action`` CSV (action ``walking`` or ``standing``; a frame
without a row is not scored). A labelled frame with no prediction counts as wrong, and as
P(walking) = 0.5 for AUROC and average precision; how many there are is under "coverage". The
majority baseline answers the labels' majority class. Calibration, latency, flicker, slices and
the curves need a probability, so they are over the predicted labelled frames. ``group_by``, a
regular expression searched in each clip name (its first group, else the whole match), gives
the same metrics per clip group.
"""

from __future__ import annotations

import csv
import json
import logging
import math
import os
import re
from collections import defaultdict
from pathlib import Path

import numpy as np
import torch
from omegaconf import DictConfig

from pedstate.errors import InputError
from pedstate.evaluation.protocol import evaluate, write_plots
from pedstate.metrics.frame_metrics import array_metrics, confusion_matrix, defined, majority_baseline
from pedstate.metrics.track_metrics import TrackPrediction
from pedstate.online.hysteresis import Hysteresis
from pedstate.tracks.detections import MAX_FRAME
from pedstate.tracks.track import LABELS
from pedstate.view.track import TrackView
from pedstate.view.worst import evaluation_worst

log = logging.getLogger(__name__)
LABEL_COLUMNS = ("clip", "track", "frame", "action")
NO_GROUP = "(no match)"
OVERALL = "overall"  # the robustness report's row of all labelled frames
Key = tuple[str, str, int]  # clip, track, frame


def track_name(value: str) -> str:
    """Track ids as ``predict`` writes them: "1", "1.0" and " 1" are all track "1".

    >>> track_name("1.0"), track_name(" 7 "), track_name("ped_3")
    ('1', '7', 'ped_3')
    """
    value = value.strip()
    try:
        number = float(value)
    except ValueError:
        return value
    return str(int(number)) if number.is_integer() else value


def read_labels(path: Path, strict: bool = True, skips: dict | None = None) -> dict[Key, int]:
    """{(clip, track, frame): 1 walking / 0 standing} of a label CSV. A row with an unknown action
    or a frame that is not a number is an error naming its line, or with ``strict`` false a
    skip counted in ``skips``; the same frame labelled twice differently is always an error."""
    if not path.is_file():
        raise InputError(path, "labels", "not found", "pass labels=<CSV with columns clip,track,frame,action>")
    out: dict[Key, int] = {}
    with open(path, newline="", encoding="utf-8-sig") as f:  # -sig: a byte-order mark (Excel's) is no header
        reader = csv.DictReader(f)
        reader.fieldnames = header(path, reader.fieldnames)
        for line, row in enumerate(reader, 2):
            action = (row["action"] or "").strip().lower()
            try:
                if action not in LABELS:
                    raise InputError(path, f"line {line}", f"action {row['action']!r}",
                                     f"action must be one of {sorted(LABELS)}")
                try:
                    key = (row["clip"].strip(), track_name(row["track"]), label_frame(row["frame"]))
                except (ValueError, AttributeError):
                    raise InputError(path, f"line {line}", f"track {row['track']!r} / frame {row['frame']!r}",
                                     f"frame must be a whole number in 0..{MAX_FRAME}, track an id") from None
            except InputError:
                if strict or skips is None:
                    raise
                skips["bad_label"] = skips.get("bad_label", 0) + 1
                continue
            if out.setdefault(key, LABELS[action]) != LABELS[action]:
                raise InputError(path, f"line {line}", f"{key} is labelled both walking and standing")
    if not out:
        raise InputError(path, "labels", "no walking or standing row")
    return out


def header(path: Path, fieldnames) -> list[str]:
    """The label CSV's column names, matched by name in any order, case and spacing aside."""
    names = [(n or "").strip().lower() for n in fieldnames or []]
    missing = [c for c in LABEL_COLUMNS if c not in names]
    if missing:
        raise InputError(path, "header", f"no column {', '.join(missing)} (found {fieldnames})",
                         "the first line must name the columns clip,track,frame,action (in any order)")
    twice = sorted({c for c in LABEL_COLUMNS if names.count(c) > 1})
    if twice:
        raise InputError(path, "header", f"column {', '.join(twice)} given twice (found {fieldnames})",
                         "name each of clip,track,frame,action once")
    return names


def label_frame(value: str) -> int:
    """A label's frame: a whole number from 0 ("12", "12.0"); ValueError otherwise (-5, 3.5, inf).

    >>> label_frame(" 12.0 ")
    12
    """
    frame = float(value)
    if not (math.isfinite(frame) and frame.is_integer() and 0 <= frame <= MAX_FRAME):
        raise ValueError(f"no frame number: {value!r}")
    return int(frame)


def predicted_clips(cfg: DictConfig, clips, perturbation=None):
    """(clip, tracks, p_walking per track, state per track) for each clip, as ``predict`` makes them;
    with a ``perturbation`` (``pedstate.tracks.perturb``), of the reader's detections so changed."""
    from pedstate.online import OnlineEstimator
    from pedstate.prediction.stream import clip_tracks, stream_clip
    from pedstate.tracks.formats import READERS
    from pedstate.tracks.linking import link_members
    from pedstate.tracks.perturb import Scene, clip_rng, perturb_detections

    hysteresis = Hysteresis(**cfg.hysteresis) if cfg.get("hysteresis") else Hysteresis(cfg.threshold, cfg.threshold)
    est = OnlineEstimator.from_checkpoint(cfg.ckpt_path, cfg.backend, cfg.max_age, cfg.image_width, hysteresis)
    scene = Scene(float(cfg.image_width), float(cfg.get("source_fps", 30)))
    for clip, fmt, path in clips:  # predict's loop, so both give the same numbers
        skips = None if cfg.strict else {}
        detections = READERS[fmt](path, skips)
        if perturbation is not None:  # people without track ids are grouped as the linker would
            rng = clip_rng(int(cfg.get("perturb_seed", 0)), perturbation.name, clip)
            detections = perturb_detections(detections, perturbation, rng, scene,
                                            lambda d: link_members(d, cfg.min_similarity, cfg.max_gap))
        tracks, how = clip_tracks(detections, clip, cfg, path, skips)
        tracks = [t for t in tracks if len(t)]
        probs, states = stream_clip(est, tracks) if tracks else ([], [])
        log.log(logging.DEBUG if perturbation else logging.INFO, "%s (%s): %d tracks (%s)%s%s", clip, fmt,
                len(tracks), how, f"; skipped {skips}" if skips else "",
                f"; perturbed: {perturbation.name}" if perturbation else "")
        yield clip, tracks, probs, states


def scored_against(p: np.ndarray, y: np.ndarray, have: np.ndarray, threshold: float) -> dict:
    """``array_metrics`` of every labelled frame, those without a prediction (``have`` False)
    wrong at the threshold and P(walking) = 0.5 for the ranking metrics.

    >>> m = scored_against(np.array([0.9, 0.2, 0.0]), np.array([1, 0, 1]), np.array([True, True, False]), 0.5)
    >>> round(m["accuracy"], 3), m["walking_recall"], m["auroc"]
    (0.667, 0.5, 1.0)
    """
    decided = array_metrics(np.where(have, p, 1.0 - y), y, threshold)  # 1 - y: the wrong class
    ranked = array_metrics(np.where(have, p, 0.5), y, threshold)
    for key in ("auroc", "walking_average_precision", "standing_average_precision"):
        decided.pop(key, None)
        if key in ranked:
            decided[key] = ranked[key]
    return decided


def coverage(y: np.ndarray, have: np.ndarray) -> dict:
    return {"labelled": int(len(y)), "predicted": int(have.sum()), "missing": int((~have).sum()),
            "missing_walking": int((~have & (y == 1)).sum()), "missing_standing": int((~have & (y == 0)).sum()),
            "fraction": float(have.mean()) if len(y) else 0.0}


def group_of(pattern: re.Pattern, clip: str) -> str:
    """The clip's group: the pattern's first group, else its whole match, else NO_GROUP.

    >>> group_of(re.compile(r"_(c\\d\\d_[a-z_]+)$"), "cmu_02_01_c02_front")
    'c02_front'
    """
    m = pattern.search(clip)
    return NO_GROUP if m is None else (m.group(1) if m.re.groups and m.group(1) is not None else m.group(0))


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


def group_scores(labels: dict[Key, int], predicted: dict[Key, float], pattern: re.Pattern | None,
                 threshold: float) -> dict[str, dict]:
    """{"overall" and each group: ``scored_against``'s metrics} of the labelled frames."""
    keys = sorted(labels)
    y = np.array([labels[k] for k in keys], np.int64)
    have = np.array([k in predicted for k in keys], bool)
    p = np.array([predicted.get(k, 0.5) for k in keys], np.float64)
    rows = {OVERALL: scored_against(p, y, have, threshold)}
    if pattern is not None:
        rows |= {name: scored_against(p[idx], y[idx], have[idx], threshold)
                 for name, idx in group_indices(pattern, keys).items()}
    return rows


def group_indices(pattern: re.Pattern, keys: list[Key]) -> dict[str, list[int]]:
    """{group: positions in ``keys`` of its labelled frames}, groups sorted by name."""
    by_group = defaultdict(list)
    for i, (clip, _, _) in enumerate(keys):
        by_group[group_of(pattern, clip)].append(i)
    return dict(sorted(by_group.items()))


def perturbed_scores(cfg: DictConfig, clips, labels: dict[Key, int], pattern: re.Pattern | None,
                     predicted: dict[Key, float]) -> dict:
    """metrics.json's "robustness": the labelled frames scored by group under each perturbation of
    ``cfg.perturb``, beside the unperturbed ``predicted``, with the drop in balanced accuracy."""
    from pedstate.evaluation.robustness import progress_line, with_drops
    from pedstate.tracks.perturb import PERTURBATIONS, relabelled

    base = with_drops(group_scores(labels, predicted, pattern, cfg.threshold), None)
    out = {"seed": int(cfg.get("perturb_seed", 0)), "source_fps": float(cfg.get("source_fps", 30)),
           "unperturbed": base, "perturbations": {}}
    for name in perturbation_names(cfg):
        change = PERTURBATIONS[name]
        p = {}
        for clip, tracks, probs, _ in predicted_clips(cfg, clips, change):
            for t, q in zip(tracks, probs):
                p.update(zip([(clip, t.track_id, int(f)) for f in t.frames], q.astype(np.float64)))
        scores = group_scores(relabelled(labels, change, out["source_fps"]), p, pattern, cfg.threshold)
        out["perturbations"][name] = with_drops(scores, base)
        log.info(progress_line(name, out["perturbations"][name]))
    return out


def perturbation_names(cfg: DictConfig) -> list[str]:
    """The names ``perturb=`` asks for; an unknown one is an InputError."""
    from pedstate.tracks.perturb import names

    spec = cfg.get("perturb")
    try:
        return names(spec if spec is None or isinstance(spec, str) else list(spec))
    except ValueError as err:
        raise InputError("config", "perturb", str(err),
                         "pass perturb=default, perturb=all or perturb=[name,...]") from None


def write_predictions(path: Path, rows) -> None:
    """predict's CSV, written to a temporary name and renamed when complete."""
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["clip", "track", "frame", "p_walking", "state"])
        writer.writerows(rows)
    os.replace(tmp, path)


def evaluate_files(cfg: DictConfig) -> float:
    """``python -m pedstate.evaluate input=... labels=...``: metrics.json, predictions.csv, plots/ and
    TensorBoard events in the run directory; returns the balanced accuracy."""
    from pedstate.prediction.stream import find_clips
    from pedstate.tracks.linking import check_linking

    out = Path(cfg.paths.output_dir)
    out.mkdir(parents=True, exist_ok=True)
    if not cfg.get("labels"):
        raise InputError(cfg.input, "labels", "input= needs labels=", "pass labels=<CSV: clip,track,frame,action>")
    pattern = None
    if cfg.get("group_by"):
        try:
            pattern = re.compile(cfg.group_by)
        except re.error as err:
            raise InputError(cfg.group_by, "group_by", f"not a regular expression ({err})") from None
    check_linking(cfg.max_gap, cfg.min_similarity, cfg.min_length)
    perturbation_names(cfg)  # an unknown name fails before any prediction
    clips = find_clips(Path(cfg.input), cfg.format)
    label_skips: dict = {}
    labels = read_labels(Path(cfg.labels), cfg.strict, label_skips)
    unknown = sorted({clip for clip, _, _ in labels} - {c for c, _, _ in clips})
    if unknown:
        raise InputError(cfg.labels, "clip", f"{len(unknown)} labelled clip(s) not in input {cfg.input}: "
                         f"{', '.join(unknown[:10])}{' ...' if len(unknown) > 10 else ''}",
                         "pass an input that holds them, or remove their rows")
    preds, rows, predicted, views = [], [], {}, defaultdict(list)
    for clip, tracks, probs, states in predicted_clips(cfg, clips):
        for t, p, walking in zip(tracks, probs, states):
            keys = [(clip, t.track_id, int(f)) for f in t.frames]
            y = np.array([labels.get(k, -1) for k in keys], np.int64)
            views[clip].append(TrackView(t.track_id, t.frames, t.keypoints, p.astype(np.float64), walking, y))
            preds.append(TrackPrediction(f"{clip}/{t.track_id}", t.frames, p.astype(np.float64), y, t.heights, None))
            predicted.update(zip(keys, p.astype(np.float64)))
            rows += [[clip, t.track_id, int(f), f"{q:.6f}", "walking" if w else "standing"]
                     for f, q, w in zip(t.frames, p, walking)]
    write_predictions(out / "predictions.csv", rows)

    keys = sorted(labels)
    y = np.array([labels[k] for k in keys], np.int64)
    have = np.array([k in predicted for k in keys])
    p = np.array([predicted.get(k, 0.5) for k in keys])
    if not have.any():
        raise InputError(cfg.labels, "labels", "no labelled frame has a prediction",
                         "check that clip names, track ids and frame numbers match the pose files")
    hysteresis = Hysteresis(**cfg.hysteresis) if cfg.get("hysteresis") else None
    result = evaluate(preds, out, 1, cfg.threshold, plots=False, hysteresis=hysteresis)  # predicted frames
    majority = int(y.mean() >= 0.5)
    result |= {
        "metrics": scored_against(p, y, have, cfg.threshold),
        "metrics_predicted_frames": result["metrics"],
        "coverage": coverage(y, have),
        "majority_class": "walking" if majority else "standing",
        "majority_baseline": defined(majority_baseline(torch.from_numpy(y), majority)),
        "confusion_matrix": {"rows_truth_cols_predicted": ["standing", "walking"],
                             "counts": confusion_matrix(np.where(have, p, 1.0 - y), y, cfg.threshold)},
    }
    if label_skips:
        log.warning("skipped label rows: %s (strict=true makes them errors)", label_skips)
        result["skipped_labels"] = label_skips
    if pattern is not None:
        result["groups"] = {"pattern": cfg.group_by, "rows": {
            name: {"metrics": scored_against(p[idx], y[idx], have[idx], cfg.threshold),
                   "coverage": coverage(y[idx], have[idx]), "clips": len({keys[i][0] for i in idx})}
            for name, idx in group_indices(pattern, keys).items()}}
    if cfg.get("perturb"):
        result["robustness"] = perturbed_scores(cfg, clips, labels, pattern, predicted)
    result["worst_clips"] = evaluation_worst(cfg, out, views)
    _report(cfg, out, preds, result)
    m = result["metrics"]
    return float(m.get("balanced_accuracy", float("nan")))


def _report(cfg: DictConfig, out: Path, preds: list[TrackPrediction], result: dict) -> None:
    """Log the metrics and the group table; plots, TensorBoard and metrics.json (atomic)."""
    m, c, base = result["metrics"], result["coverage"], result["majority_baseline"]
    fmt = lambda d, k: f"{d[k]:.3f}" if k in d else "n/a"  # noqa: E731
    log.info("%d labelled frames, %d predicted (%d without a prediction, counted wrong): balanced accuracy %s "
             "(majority baseline, %s: %s), walking recall %s, standing recall %s, AUROC %s", c["labelled"],
             c["predicted"], c["missing"], fmt(m, "balanced_accuracy"), result["majority_class"],
             fmt(base, "balanced_accuracy"), fmt(m, "walking_recall"), fmt(m, "standing_recall"), fmt(m, "auroc"))
    start = result["track_start"]
    log.info("by position in the track (frames since its first): %s", "; ".join(
        f"{name}: walking recall {fmt(row, 'walking_recall')}, standing recall {fmt(row, 'standing_recall')}"
        for name, row in start.items()))
    groups = result.get("groups", {}).get("rows")
    if groups:
        log.info("by clip group (group_by=%s):\n%s", cfg.group_by, group_table(groups))
    robustness = result.get("robustness")
    if robustness:
        from pedstate.atomic import replacing
        from pedstate.evaluation.robustness import robustness_markdown, robustness_table

        log.info("robustness (balanced accuracy, in brackets the drop from unperturbed; positive is worse):\n%s",
                 robustness_table(robustness))
        with replacing(out / "robustness.md") as (tmp,):
            tmp.write_text(robustness_markdown(robustness))
    if cfg.plots:
        from lightning.pytorch.loggers import TensorBoardLogger

        tb = TensorBoardLogger(save_dir=str(out), name="tensorboard", version="", default_hp_metric=False)
        result["plots"] = write_plots(preds, result, out / "plots", [tb], timelines=cfg.timelines)
        if groups and result["plots"]:
            from pedstate.evaluation import plots

            fig = plots.groups_figure({n: g["metrics"] for n, g in groups.items()}, cfg.group_by, cfg.threshold)
            result["plots"].append(str(plots.save(fig, out / "plots" / "groups.png")))
            tb.experiment.add_figure("test/groups", fig, close=False)
        scalars = {f"test/{k}": v for k, v in m.items() if isinstance(v, float)}
        scalars |= {f"test_group/{n}/{k}": g["metrics"][k] for n, g in (groups or {}).items()
                    for k in ("balanced_accuracy", "walking_recall", "standing_recall", "auroc") if k in g["metrics"]}
        if robustness:
            from pedstate.evaluation.robustness import robustness_scalars

            scalars |= robustness_scalars(robustness)
            if result["plots"]:  # matplotlib is there
                from pedstate.evaluation import plots

                fig = plots.robustness_figure(robustness)
                result["plots"].append(str(plots.save(fig, out / "plots" / "robustness.png")))
                tb.experiment.add_figure("robustness/drops", fig, close=False)
        tb.log_metrics(scalars, step=0)
        tb.finalize("success")
    metrics = {"checkpoint": str(Path(cfg.ckpt_path).resolve()), "input": str(Path(cfg.input).resolve()),
               "labels": str(Path(cfg.labels).resolve()), **result}
    tmp = out / ".metrics.json.tmp"
    tmp.write_text(json.dumps(metrics, indent=2))
    os.replace(tmp, out / "metrics.json")
    log.info("metrics: %s; predictions: %s", out / "metrics.json", out / "predictions.csv")
