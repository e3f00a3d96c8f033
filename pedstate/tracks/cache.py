"""Parsed tracks cached on disk, keyed by content, written atomically, loaded without pickle.

The key hashes the parser version, the parse options and each source file's path, size
and modification time, so an edited annotation file or a new parser makes a new entry.
Entries are uncompressed ``.npz`` archives of plain arrays (``allow_pickle=False``: loading
a cache never runs code); a half-written or corrupt entry fails its zip CRC or key check
and is rebuilt. Writes go to a temporary file that ``os.replace`` puts in place.

Example:
    >>> import tempfile
    >>> from pedstate.tracks.track import Track
    >>> t = Track("v", "1b", [3, 4], np.zeros((2, 17, 3)), [[0, 0, 1, 2]] * 2, [1, 0], [False] * 2)
    >>> cache = TrackCache(tempfile.mkdtemp())
    >>> cache.save("k", pack([t]))
    >>> [(u.key, u.frames.tolist(), u.labels.tolist()) for u in unpack(cache.load("k"))]
    [('v/1b', [3, 4], [1, 0])]
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import zipfile
from pathlib import Path

import numpy as np

from pedstate.tracks.keypoints import NUM_JOINTS
from pedstate.tracks.track import Track

log = logging.getLogger(__name__)
VERSION = 2  # bump whenever what the parsers produce changes
PER_FRAME = ("frames", "boxes", "labels", "occlusion", "ego")


def file_key(paths, **options) -> str:
    """Hash of the parser version, the options, and each file's path, size and mtime."""
    h = hashlib.sha256(f"pedstate-tracks v{VERSION} {json.dumps(options, sort_keys=True)}\n".encode())
    for p in paths:
        try:
            st = os.stat(p)
            h.update(f"{os.path.abspath(p)}|{st.st_size}|{st.st_mtime_ns}\n".encode())
        except FileNotFoundError:
            h.update(f"{os.path.abspath(p)}|absent\n".encode())
    return h.hexdigest()[:32]


def pack(tracks: list[Track], **extra: np.ndarray) -> dict[str, np.ndarray]:
    """Tracks (poses left out: they are attached after loading) -> flat arrays."""
    lengths = np.array([len(t) for t in tracks], np.int64)
    out = {"video": np.array([t.video for t in tracks], dtype=str), "track_id": np.array([t.track_id for t in tracks], dtype=str),
           "image_width": np.array([t.image_width for t in tracks], np.float64),
           "offsets": np.concatenate([[0], np.cumsum(lengths)])}  # fmt: skip
    for name in PER_FRAME:
        parts = [getattr(t, name) for t in tracks]
        out[name] = np.concatenate(parts) if parts else np.zeros((0, 4) if name == "boxes" else 0)
    return {**out, **extra}


def unpack(arrays: dict[str, np.ndarray]) -> list[Track]:
    o = arrays["offsets"]
    return [Track(str(v), str(k), arrays["frames"][a:b], np.zeros((b - a, NUM_JOINTS, 3), np.float32),
                  arrays["boxes"][a:b], arrays["labels"][a:b].copy(), np.zeros(b - a, bool),
                  arrays["occlusion"][a:b], float(w), ego=arrays["ego"][a:b])
            for v, k, w, a, b in zip(arrays["video"], arrays["track_id"], arrays["image_width"], o[:-1], o[1:])]


class TrackCache:
    """A directory of cache entries, one ``<key>.npz`` each."""

    def __init__(self, directory: str | Path):
        self.dir = Path(directory)

    def path(self, key: str) -> Path:
        return self.dir / f"{key}.npz"

    def load(self, key: str) -> dict[str, np.ndarray] | None:
        """The entry's arrays, or None if it is absent or unreadable (then it is removed)."""
        path = self.path(key)
        try:
            with np.load(path, allow_pickle=False) as z:
                arrays = {name: z[name] for name in z.files}
            if str(arrays.pop("__key__", "")) != key:
                raise ValueError("key mismatch")
            return arrays
        except FileNotFoundError:
            return None
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as err:
            log.warning("cache entry %s is unreadable (%s); rebuilding it", path, err)
            path.unlink(missing_ok=True)
            return None

    def save(self, key: str, arrays: dict[str, np.ndarray]) -> None:
        self.dir.mkdir(parents=True, exist_ok=True)
        tmp = self.dir / f".{key}.{os.getpid()}.tmp"
        with open(tmp, "wb") as f:
            np.savez(f, __key__=np.array(key), **arrays)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, self.path(key))
