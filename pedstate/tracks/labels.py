"""The labels of pose files: a ``clip,track,frame,action`` CSV (action ``walking`` or ``standing``;
a frame without a row is not scored), as ``python -m pedstate.evaluate input=... labels=...``
(``files``) and ``python -m pedstate.view labels=...`` read it. Track ids are matched as predict
writes them (``pedstate.tracks.track.track_name``).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

from pedstate.errors import InputError
from pedstate.tracks.detections import MAX_FRAME
from pedstate.tracks.track import LABELS, track_name

LABEL_COLUMNS = ("clip", "track", "frame", "action")
Key = tuple[str, str, int]  # clip, track, frame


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
