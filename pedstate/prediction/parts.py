r"""The finished clips of a corpus predict, kept on disk until the whole output is written.

Each clip's rows go to their own part file (``<index>-<input hash>.csv``, written whole or not
at all) in a hidden directory beside the output, ``.<output name>.parts/``. A run that stops
half-way (a clip that cannot be read, a lost worker or scheduler, Ctrl-C) leaves its finished
clips there; the same command run again predicts only the others. The directory is keyed by
the settings and the list of clips: a run with other settings or other clips starts afresh.
Each part is keyed by its clip's input (size and modification time of its files): a clip whose
file changed is predicted again. When every clip is done, the parts are joined under the header
into the output (a temporary name, then renamed) and the directory is removed.

Example:
    >>> import tempfile
    >>> root = Path(tempfile.mkdtemp())
    >>> clips = [(name, "alphapose", root / f"{name}.json") for name in ("a", "b")]
    >>> for _, _, path in clips:
    ...     _ = path.write_text("[]")
    >>> store = PartStore(root / "preds.csv", {"threshold": 0.5}, clips)
    >>> store.missing(), store.write(1, "b,1,0,0.5,walking\r\n"), store.missing()
    ([0, 1], None, [0])
    >>> PartStore(root / "preds.csv", {"threshold": 0.5}, clips).missing()  # the same run again
    [0]
    >>> store.write(0, "a,1,0,0.2,standing\r\n"); store.join(["clip", "track", "frame", "p_walking", "state"])
    2
    >>> (root / "preds.csv").read_text().splitlines(), store.dir.exists()
    (['clip,track,frame,p_walking,state', 'a,1,0,0.2,standing', 'b,1,0,0.5,walking'], False)
"""

from __future__ import annotations

import csv
import hashlib
import json
import logging
import shutil
from pathlib import Path

from pedstate.atomic import replacing

log = logging.getLogger(__name__)
KEY_FILE = "run.key"  # not .json: a part directory inside an input directory is no pose folder


def signature(path: Path) -> list:
    """What says a clip's input changed: size and modification time of the file, or of each
    pose file of an OpenPose directory."""
    files = [path] if path.is_file() else sorted(path.glob("*.json"))
    return [[f.name, (st := f.stat()).st_size, st.st_mtime_ns] for f in files]


def sha256(value) -> str:
    return hashlib.sha256(json.dumps(value, sort_keys=True, default=str).encode()).hexdigest()


class PartStore:
    """Part files of one output, for the settings ``settings`` and the clips ``clips``
    ((name, format, path) as ``find_clips`` gives them)."""

    def __init__(self, out: Path, settings: dict, clips: list):
        self.out = Path(out)
        self.dir = self.out.with_name(f".{self.out.name}.parts")
        listing = [[name, fmt, str(Path(path).resolve())] for name, fmt, path in clips]
        self.key = {"sha256": sha256({"settings": settings, "clips": listing}), "clips": len(clips)}
        self.names = [f"{i:07d}-{sha256([clip, signature(Path(clip[2]))])[:16]}.csv" for i, clip in enumerate(listing)]
        key_file = self.dir / KEY_FILE
        if self.dir.is_dir():
            if key_file.is_file() and json.loads(key_file.read_text()) == self.key:
                return
            log.info("%s: finished clips of another run (other settings or changed inputs): starting afresh", self.dir)
            shutil.rmtree(self.dir)
        self.dir.mkdir(parents=True)
        with replacing(key_file) as (tmp,):
            tmp.write_text(json.dumps(self.key))

    def part(self, index: int) -> Path:
        return self.dir / self.names[index]

    def missing(self) -> list[int]:
        """The indices of the clips that have no part yet."""
        return [i for i in range(len(self.names)) if not self.part(i).is_file()]

    def write(self, index: int, text: str) -> None:
        """Clip ``index``'s rows (CSV text, as ``csv.writer`` writes them) as its part."""
        with replacing(self.part(index)) as (tmp,), open(tmp, "w", newline="") as f:
            f.write(text)

    def join(self, header: list[str]) -> int:
        """The output: the header, then every part in clip order (a temporary name, renamed when
        complete); the parts removed. Returns the rows written."""
        n_rows = 0
        with replacing(self.out) as (tmp,), open(tmp, "w", newline="") as f:
            csv.writer(f).writerow(header)
            for i in range(self.key["clips"]):
                with open(self.part(i), newline="") as part:
                    text = part.read()
                f.write(text)
                n_rows += text.count("\n")
        shutil.rmtree(self.dir)
        return n_rows
