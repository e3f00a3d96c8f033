"""Per-track features on disk, memory-mapped, so datasets larger than RAM can train.

Layout of one cache entry, ``<root>/<key>/``::

    meta.json                  what the entry was built from, and its subsets' sizes
    <subset>/offsets.npy       (tracks + 1,) int64: track i is rows offsets[i]:offsets[i+1]
    <subset>/keys.json         track keys, in order
    <subset>/labels.npy        (frames,) int8
    <subset>/frames.npy        (frames,) int64
    <subset>/height.npy        (frames,) float32 box height, pixels
    <subset>/occlusion.npy     (frames,) int8
    <subset>/<group>.npy       (frames, d) float32, all tracks end to end
    <subset>/<group>.flip.npy  the mirrored tracks' features (subsets built with flip)

Arrays open with ``np.load(mmap_mode="r")``: a track's features are views that page in
from disk as windows touch them. The key hashes the track source's description (for a JAAD
tree or the embedded default: its settings and the path, size and modification time of every
file it reads) and the feature configuration, so an edited annotation or pose file, or a
change of settings, builds a new entry. An entry is written to a temporary directory and
moved into place with ``os.replace``: readers never see half an entry, and an entry that
fails its checks (interrupted copy, damaged file, a non-finite value) is rebuilt.

Example:
    >>> import tempfile
    >>> from pedstate.synthetic.workload import GaitTracks
    >>> from pedstate.features import FeatureConfig
    >>> root, src = tempfile.mkdtemp(), GaitTracks(800, 300, 0)
    >>> tracks = load_or_build(root, src, FeatureConfig(), flip={"train"})
    >>> type(tracks["train"][0].features["angle"]).__name__
    'memmap'
"""

from __future__ import annotations

import json
import logging
import shutil
import tempfile
from dataclasses import asdict
from pathlib import Path

import numpy as np

from pedstate.atomic import publish_dir
from pedstate.cache import content_key
from pedstate.features import FeatureConfig
from pedstate.sequences.windows import TrackFeatures

log = logging.getLogger(__name__)
VERSION = 2  # bump when the layout or the feature code's output changes


def describe(source) -> dict:
    """A source's identity: ``source.cache_key()`` where it has one, else its class and settings."""
    if hasattr(source, "cache_key"):
        return {"key": source.cache_key()}
    cls = type(source)
    return {"class": f"{cls.__module__}.{cls.__qualname__}",
            "settings": {k: str(v) for k, v in sorted(vars(source).items())}}


def cache_key(source, cfg: FeatureConfig) -> str:
    return content_key({"version": VERSION, "source": describe(source), "features": asdict(cfg)})


def load_or_build(root, source, cfg: FeatureConfig, flip: set[str]) -> dict[str, list[TrackFeatures]]:
    """The cached features of ``source`` under ``cfg``; built (source loaded, features
    extracted) on a miss. ``flip``: subsets that also store mirrored features."""
    entry = Path(root) / cache_key(source, cfg)
    if entry.exists():
        try:
            return read(entry)
        except Exception as err:  # noqa: BLE001 (any damage means: rebuild)
            log.warning("feature cache %s is damaged (%s); rebuilding it", entry, err)
            shutil.rmtree(entry, ignore_errors=True)
    raw = source.load()
    tracks = {k: TrackFeatures.many(v, cfg, flip=k in flip) for k, v in raw.items()}
    write(entry, tracks, {"source": describe(source), "features": asdict(cfg)})
    log.info("feature cache written: %s", entry)
    return read(entry)


def write(entry: Path, tracks: dict[str, list[TrackFeatures]], about: dict) -> None:
    entry.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{entry.name}.", dir=entry.parent))
    try:
        sizes = {}
        for subset, items in tracks.items():
            d = tmp / subset
            d.mkdir()
            lengths = [len(t) for t in items]
            np.save(d / "offsets.npy", np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64))
            (d / "keys.json").write_text(json.dumps([t.key for t in items]))
            np.save(d / "labels.npy", _cat([t.labels for t in items], np.int8))
            np.save(d / "frames.npy", _cat([t.frames for t in items], np.int64))
            np.save(d / "height.npy", _cat([t.height for t in items], np.float32))
            np.save(d / "occlusion.npy", _cat([t.occlusion for t in items], np.int8))
            flipped = any(t.flipped is not t.features for t in items)
            for g in items[0].features if items else []:
                np.save(d / f"{g}.npy", _cat([t.features[g] for t in items], np.float32))
                if flipped:
                    np.save(d / f"{g}.flip.npy", _cat([t.flipped[g] for t in items], np.float32))
            sizes[subset] = {"tracks": len(items), "frames": int(sum(lengths)),
                             "groups": list(items[0].features) if items else [], "flip": flipped}
        (tmp / "meta.json").write_text(json.dumps({**about, "version": VERSION, "subsets": sizes}, indent=1))
        publish_dir(tmp, entry, lambda d: (d / "meta.json").is_file())
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _cat(arrays, dtype):
    return np.concatenate(arrays).astype(dtype, copy=False) if arrays else np.zeros(0, dtype)


def all_finite(a: np.ndarray, rows: int = 1 << 16) -> bool:
    """``np.isfinite(a).all()`` a block of rows at a time: a memory-mapped array larger than RAM
    pages through once, with no full-size temporary."""
    return all(np.isfinite(a[i:i + rows]).all() for i in range(0, len(a), rows))


def read(entry: Path) -> dict[str, list[TrackFeatures]]:
    """Open an entry memory-mapped; raises if any part is missing or inconsistent."""
    meta = json.loads((entry / "meta.json").read_text())
    if meta.get("version") != VERSION:
        raise ValueError(f"cache version {meta.get('version')} != {VERSION}")
    out = {}
    for subset, info in meta["subsets"].items():
        d = entry / subset
        off = np.load(d / "offsets.npy")
        keys = json.loads((d / "keys.json").read_text())
        arrays = {name: np.load(d / f"{name}.npy", mmap_mode="r") for name in ("labels", "frames", "height", "occlusion")}
        for g in info["groups"]:
            arrays[g] = np.load(d / f"{g}.npy", mmap_mode="r")
            if info["flip"]:
                arrays[g + "~flip"] = np.load(d / f"{g}.flip.npy", mmap_mode="r")
        n = info["frames"]
        if len(off) != info["tracks"] + 1 or len(keys) != info["tracks"] or off[-1] != n or \
                any(len(a) != n for a in arrays.values()):
            raise ValueError(f"{d}: sizes disagree with meta.json")
        for name, a in arrays.items():  # features are finite for every input: anything else is damage
            if a.dtype.kind == "f" and not all_finite(a):
                raise ValueError(f"{d}/{name.replace('~flip', '.flip')}.npy holds non-finite values")
        out[subset] = [TrackFeatures(
            key, {g: arrays[g][s:e] for g in info["groups"]},
            {g: arrays[g + "~flip" if info["flip"] else g][s:e] for g in info["groups"]},
            arrays["labels"][s:e], arrays["frames"][s:e], arrays["height"][s:e], arrays["occlusion"][s:e])
            for key, s, e in zip(keys, off[:-1], off[1:])]  # fmt: skip
    return out
