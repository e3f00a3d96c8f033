"""Which files under predict's (and evaluate's, view's) ``input=`` are clips, and an output
that would overwrite them refused.

A clip is an AlphaPose file (its stem) or an OpenPose directory of per-frame files (its name).

Example:
    >>> import json, tempfile
    >>> root = Path(tempfile.mkdtemp())
    >>> _ = (root / "walk.json").write_text(json.dumps([]))
    >>> [(name, fmt) for name, fmt, _ in find_clips(root)]
    [('walk', 'alphapose')]
"""

from __future__ import annotations

import logging
from pathlib import Path

from pedstate.errors import InputError

log = logging.getLogger(__name__)


def find_clips(path: Path, fmt: str = "auto") -> list[tuple[str, str, Path]]:
    """(clip name, format, path) for each clip under ``input``."""
    if not path.exists():
        raise InputError(path, "input", "not found", "pass input=<AlphaPose JSON | directory of them | OpenPose dir>")
    if path.is_file():
        return [(path.stem, "alphapose" if fmt == "auto" else fmt, path)]
    files = sorted(path.glob("*.json"))
    if fmt == "openpose" or (fmt == "auto" and files and is_openpose(files[0])):
        return [(path.name, "openpose", path)]
    dirs = sorted(d for d in path.iterdir() if d.is_dir() and any(d.glob("*.json")))
    if files:
        if dirs:  # a clip per file; the folders are not read, and the log says so
            log.warning("%s: %d folder(s) of pose files beside its %d %s files are not read: %s (pass input=<folder> "
                        "to predict one)", path, len(dirs), len(files), "AlphaPose" if fmt == "auto" else fmt,
                        ", ".join(d.name for d in dirs[:5]) + (", ..." if len(dirs) > 5 else ""))
        return [(f.stem, "alphapose" if fmt == "auto" else fmt, f) for f in files]
    if dirs and fmt in ("auto", "openpose"):
        return [(d.name, "openpose", d) for d in dirs]
    raise InputError(path, "input", "no pose files (*.json) in this directory or its subdirectories")


def is_openpose(path: Path) -> bool:
    if path.name.endswith("_keypoints.json"):
        return True
    with open(path) as f:
        return f.read(64).lstrip().startswith("{")  # OpenPose: one object per frame; AlphaPose: a list


def check_output(out: Path, input_path: Path, clips) -> None:
    """Refuse an output that would overwrite the input: the two swapped or given the same path."""
    inputs = {input_path.resolve(), *(p.resolve() for _, _, p in clips)}
    target = out.resolve()
    if target in inputs or any(parent in inputs and parent.is_file() for parent in target.parents):
        raise InputError(out, "output", f"is the input ({input_path}): writing it would destroy the poses",
                         "pass output=<a new .csv path>, e.g. output=preds.csv")
    if target.suffix == ".json" and input_path.is_dir() and input_path.resolve() in target.parents:
        raise InputError(out, "output", "a .json inside the input directory would be read as a clip next time",
                         "pass output=<a .csv path outside the input directory>")
