"""What every on-disk cache here shares: keys from content, entries written atomically and
checked when read, no pickle.

A key hashes what an entry derives from: a tag naming the producer and its version, its
options, and each source file's path, size and modification time (``file_key``), or any
JSON-ready description (``content_key``); an edited file or a new producer makes a new entry.
``ArrayCache`` keeps uncompressed ``.npz`` archives of plain arrays (``allow_pickle=False``:
loading a cache never runs code); a half-written or corrupt entry fails its zip CRC or key
check and is rebuilt. Writes go to a temporary name that ``os.replace`` puts in place
(``pedstate.atomic.publish_dir`` for a directory). The parsed-tracks cache (``pedstate.tracks.jaad``) and the
memory-mapped features (``pedstate.sequences.on_disk``) are built on these.

Example:
    >>> import tempfile
    >>> cache = ArrayCache(tempfile.mkdtemp())
    >>> cache.save("k", {"frames": np.arange(3)})
    >>> cache.load("k")["frames"].tolist(), cache.load("other")
    ([0, 1, 2], None)
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import zipfile
from pathlib import Path

import numpy as np

from pedstate.atomic import replacing

log = logging.getLogger(__name__)


def file_key(paths, tag: str, **options) -> str:
    """Hash of the producer's ``tag``, the options, and each file's path, size and mtime."""
    h = hashlib.sha256(f"{tag} {json.dumps(options, sort_keys=True)}\n".encode())
    for p in paths:
        try:
            st = os.stat(p)
            h.update(f"{os.path.abspath(p)}|{st.st_size}|{st.st_mtime_ns}\n".encode())
        except FileNotFoundError:
            h.update(f"{os.path.abspath(p)}|absent\n".encode())
    return h.hexdigest()[:32]


def content_key(description: dict, length: int = 16) -> str:
    """Hash of a JSON-ready description of what an entry derives from."""
    return hashlib.sha256(json.dumps(description, sort_keys=True).encode()).hexdigest()[:length]


class ArrayCache:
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
        with replacing(self.path(key), key="cache", fsync=True,
                       fix="free space on its disk, or use another cache: PEDSTATE_CACHE=<dir>") as (tmp,):
            with open(tmp, "wb") as f:  # a file object: np.savez would append .npz to a name
                np.savez(f, __key__=np.array(key), **arrays)
