"""``python -m pedstate.view input=<poses> [predictions=preds.csv | ckpt_path=...] [labels=<CSV>]
[video=<file>] [output=view.mp4]``: one clip's poses, its predictions and labels -> a video (or one
frame) and a contact sheet (see conf/view.yaml).

The clip is read and linked into tracks by predict's own functions, so track ids are those of
predict's CSV. Predictions come from that CSV (``predictions=``) or are made here as predict
makes them (``pedstate.prediction.stream.estimator`` and ``stream_clip``; ``ckpt_path``, else the
shipped model). A command (it reads evaluate's label CSVs); the drawing is ``pedstate.view.clip``.
"""

from __future__ import annotations

import csv
import logging
import math
from pathlib import Path

import numpy as np
from omegaconf import DictConfig

from pedstate.cli import command, stoppable
from pedstate.errors import InputError
from pedstate.view.track import TrackView

log = logging.getLogger("pedstate.view")  # not "__main__" when run with -m


def view(cfg: DictConfig) -> list[Path]:
    """Write ``cfg.output`` and ``cfg.sheet`` for the clip ``cfg.clip`` of ``cfg.input``; returns the paths."""
    from pedstate.prediction.inputs import find_clips
    from pedstate.prediction.stream import estimator, read_clip, stream_clip
    from pedstate.tracks.linking import check_linking
    from pedstate.view import video as vio
    from pedstate.view.clip import write_clip

    output, sheet = outputs(cfg)
    check_linking(cfg.max_gap, cfg.min_similarity, cfg.min_length)
    clip, fmt, path = pick_clip(find_clips(Path(cfg.input), cfg.format), cfg)
    source = Path(cfg.video) if cfg.get("video") else None
    canvas = vio.video_size(source) if source else (int(cfg.image_width), int(cfg.canvas_height))
    tracks, how, _ = read_clip(clip, fmt, path, cfg)
    if not tracks:
        raise InputError(path, "input", f"clip {clip} has no detection to draw")
    if cfg.get("predictions"):
        probs, walking = from_csv(Path(cfg.predictions), clip, tracks, cfg.threshold)
    else:
        probs, walking = stream_clip(estimator(cfg), tracks)
    labels = None
    if cfg.get("labels"):
        from pedstate.tracks.labels import read_labels

        by_key = read_labels(Path(cfg.labels), cfg.strict, {})
        labels = [np.array([by_key.get((clip, t.track_id, int(f)), -1) for f in t.frames], np.int8) for t in tracks]
    views = [TrackView(t.track_id, t.frames, t.keypoints, np.asarray(p, np.float64), np.asarray(w, bool),
                       None if labels is None else labels[k])
             for k, (t, p, w) in enumerate(zip(tracks, probs, walking))]
    log.info("%s (%s): %d tracks (%s), %d frames", clip, fmt, len(tracks), how, sum(len(t) for t in tracks))
    written = write_clip(views, clip, output, sheet, canvas, int(cfg.width), float(cfg.fps), bool(cfg.crop), source,
                         frame_range(cfg), int(cfg.sheet_tiles), still=cfg.get("still"))
    log.info("wrote %s", ", ".join(map(str, written)))
    return written


def outputs(cfg: DictConfig) -> tuple[Path | None, Path | None]:
    """The video and sheet paths (``sheet: auto`` beside the video); an error where there is neither."""
    output = Path(cfg.output) if cfg.get("output") else None
    sheet = cfg.get("sheet")
    if sheet == "auto":
        sheet = output.with_name(f"{output.stem}_sheet.png") if output else Path("view_sheet.png")
    sheet = Path(sheet) if sheet else None
    if output is None and sheet is None:
        raise InputError("config", "output", "nothing to write: output and sheet are both null",
                         "pass output=<name>.mp4 or <name>.gif, or sheet=<name>.png")
    if output is not None and output.suffix.lower() not in (".mp4", ".gif", ".png"):
        raise InputError(output, "output", f"unknown video format {output.suffix!r}",
                         "name it <name>.mp4, <name>.gif or <name>.png (one frame)")
    if sheet is not None and sheet.suffix.lower() != ".png":
        raise InputError(sheet, "sheet", "the contact sheet is a PNG", "pass sheet=<name>.png")
    return output, sheet


def frame_range(cfg: DictConfig) -> tuple[int, int] | None:
    if cfg.get("frames") is None:
        return None
    try:
        first, last = (int(f) for f in cfg.frames)
    except (TypeError, ValueError):
        raise InputError("config", "frames", f"must be [first, last], got {cfg.frames!r}", "e.g. frames=[0,299]") \
            from None
    if not 0 <= first <= last:
        raise InputError("config", "frames", f"[{first}, {last}] is no range", "pass 0 <= first <= last")
    return first, last


def pick_clip(clips, cfg: DictConfig):
    """The clip named ``cfg.clip``, or the only one."""
    names = [c[0] for c in clips]
    if cfg.get("clip"):
        for c in clips:
            if c[0] == str(cfg.clip):
                return c
        raise InputError(cfg.input, "clip", f"no clip {cfg.clip!r} in the input",
                         f"choose from {', '.join(names[:8])}{' ...' if len(names) > 8 else ''}")
    if len(clips) > 1:
        raise InputError(cfg.input, "clip", f"the input holds {len(clips)} clips",
                         f"pass clip=<one of {', '.join(names[:5])}{' ...' if len(names) > 5 else ''}>")
    return clips[0]


def from_csv(path: Path, clip: str, tracks, threshold: float) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """p_walking and state per track of ``clip`` from predict's CSV (NaN and standing where a
    frame has no row); a bad row is an error naming its line."""
    from pedstate.tracks.track import track_name

    if not path.is_file():
        raise InputError(path, "predictions", "not found",
                         "pass predictions=<predict's CSV>, or leave it out to predict")
    rows: dict[tuple[str, int], tuple[float, bool]] = {}
    with open(path, newline="", encoding="utf-8-sig") as f:
        reader = csv.DictReader(f)
        missing = [c for c in ("clip", "track", "frame", "p_walking") if c not in (reader.fieldnames or [])]
        if missing:
            raise InputError(path, "header", f"no column {', '.join(missing)} (found {reader.fieldnames})",
                             "predict's CSV has clip,track,frame,p_walking,state")
        for line, row in enumerate(reader, 2):
            if row["clip"] != clip:
                continue
            try:
                p, frame = float(row["p_walking"]), int(float(row["frame"]))
                if not (math.isfinite(p) and 0.0 <= p <= 1.0):
                    raise ValueError
            except (TypeError, ValueError):
                raise InputError(path, f"line {line}", f"frame {row['frame']!r} / p_walking {row['p_walking']!r}",
                                 "frame must be a whole number, p_walking a number in [0, 1]") from None
            state = (row.get("state") or "").strip().lower()
            rows[(track_name(row["track"]), frame)] = (p, state == "walking" if state else p >= threshold)
    if not rows:
        raise InputError(path, "clip", f"no row of clip {clip!r}", "pass the CSV predict wrote for this input")
    probs, walking = [], []
    for t in tracks:
        got = [rows.get((t.track_id, int(f)), (math.nan, False)) for f in t.frames]
        probs.append(np.array([g[0] for g in got]))
        walking.append(np.array([g[1] for g in got]))
    matched = sum(int(np.isfinite(p).sum()) for p in probs)
    if not matched:
        raise InputError(path, "track", f"no row matches a track of clip {clip!r}",
                         "use the CSV predict wrote with the same input and linking settings")
    return probs, walking


@command("view")
def main(cfg) -> list:
    with stoppable():  # SIGTERM as Ctrl-C: no half-written video left
        return view(cfg)


if __name__ == "__main__":
    main()
