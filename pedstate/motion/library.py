"""The motion library: COCO-17 (+ toes) 3D joints of real recordings, labelled per frame at 30 fps.

On disk (a directory): ``motion.npz`` with ``root`` (N,3) int32 mm (the pelvis, i.e. the hip
midpoint, in the recording's floor frame), ``points`` (N,19,3) int16 mm relative to it, ``labels``
(N,) int8 (``pedstate.motion.labels``), ``glitch`` (N,) bool and ``offsets`` (R+1,): recording r is
rows offsets[r]:offsets[r+1]; ``recordings.json``, one entry per recording (name, source,
performer, kind, source_fps, frames, labels, licence, ...). The package ships one built from
published mocap (``LIBRARY_DIR``; ``NOTICE.md`` there has the licences); ``python -m
pedstate.motion import`` builds or extends one from a user's BVH files.
"""

from __future__ import annotations

import csv
import hashlib
import json
import re
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from pedstate.atomic import replacing
from pedstate.errors import InputError
from pedstate.motion import bvh, labels, maps

LIBRARY_DIR = Path(__file__).resolve().parent / "library"  # the shipped library
FILE, META = "motion.npz", "recordings.json"


@dataclass
class Recording:
    """One recording at 30 fps: points (T,19,3) metres, z up, floor 0; labels (T,) int8; glitch (T,)."""

    meta: dict
    points: np.ndarray
    labels: np.ndarray
    glitch: np.ndarray


def convert(path: str | Path, jmap: maps.JointMap, meta: dict | None = None) -> Recording:
    """A BVH file -> Recording: kinematics through ``jmap``, the map's blend-in dropped, jumps flagged
    at the native rate (leading and trailing ones cut), resampled to 30 fps, labelled."""
    b = bvh.read(path)
    pts = maps.to_points(b, jmap, path)
    fps = b.fps
    pts = pts[int(round(jmap.blend_in * fps)):]
    bad = labels.glitches(pts, fps)
    good = np.flatnonzero(~bad)
    if len(good) < fps:
        raise InputError(path, "MOTION", f"less than 1 s of frames without jumps ({len(good)} of {len(pts)})",
                         "check the map fits this rig (--map)")
    pts, bad = pts[good[0]:good[-1] + 1], bad[good[0]:good[-1] + 1]
    p30 = labels.resample(pts, fps)
    t30 = np.arange(len(p30)) / labels.FPS
    bad30 = np.interp(t30, np.arange(len(bad)) / fps, bad.astype(float)) > 0
    lab = labels.frame_labels(p30, bad30)
    counts = {"walking": int((lab == 1).sum()), "standing": int((lab == 0).sum()), "unlabelled": int((lab == -1).sum())}
    kind = "walk" if counts["walking"] > counts["standing"] else "stand"
    stem = Path(path).stem
    info = {"name": f"{jmap.name}_{stem}", "file": Path(path).name, "map": jmap.name,
            "performer": f"{jmap.name}_{stem.split('_')[0]}", "kind": kind, "source_fps": round(fps, 3),
            "source_frames": len(b.motion), "frames": len(p30), "seconds": round(len(p30) / labels.FPS, 2),
            "labels": counts, "glitch_frames": int(bad30.sum()), **(meta or {})}
    return Recording(info, p30.astype(np.float32), lab, bad30)


def read_index(path: str | Path) -> dict[str, dict]:
    """index.csv (a ``file`` column, others kept as metadata) -> file name -> metadata."""
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as err:
        raise InputError(path, "index", f"cannot be read ({err.strerror})", "pass a CSV with a 'file' column") from None
    if rows and "file" not in rows[0]:
        raise InputError(path, "header", "no 'file' column", "name each BVH file in a 'file' column")
    keep = ("kind", "description", "repo", "commit", "path", "licence")
    return {Path(r["file"]).name: {k: r[k] for k in keep if r.get(k)} for r in rows}


class Library:
    """A library directory, read whole (a few MB)."""

    def __init__(self, directory: str | Path | None = None):
        self.directory = Path(directory) if directory else LIBRARY_DIR
        npz, meta = self.directory / FILE, self.directory / META
        if not npz.is_file() or not meta.is_file():
            raise InputError(self.directory, FILE, f"no motion library here ({FILE} and {META})",
                             "build one with python -m pedstate.motion import <BVH dir> --output <dir>")
        with np.load(npz) as z:
            self._z = {k: z[k] for k in z.files}
        self.meta = json.loads(meta.read_text())
        self.offsets = self._z["offsets"]

    def __len__(self) -> int:
        return len(self.meta)

    @cached_property
    def digest(self) -> str:
        """What the library's content hashes to: part of a generated dataset's cache key."""
        return hashlib.sha1((self.directory / FILE).read_bytes()).hexdigest()[:12]

    def recording(self, r: int) -> Recording:
        a, b = self.offsets[r], self.offsets[r + 1]
        root = self._z["root"][a:b].astype(np.float32) / 1000
        pts = self._z["points"][a:b].astype(np.float32) / 1000 + root[:, None]
        return Recording(self.meta[r], pts, self._z["labels"][a:b], self._z["glitch"][a:b])

    def recordings(self) -> list[Recording]:
        return [self.recording(r) for r in range(len(self))]

    @cached_property
    def runs(self) -> list[tuple[int, int, int, int]]:
        """(recording, start, stop, label) of every run of one label (glitch-free by construction)."""
        out = []
        for r in range(len(self)):
            lab = self._z["labels"][self.offsets[r]:self.offsets[r + 1]]
            cuts = np.flatnonzero(np.diff(lab)) + 1
            out += [(r, int(a), int(b), int(lab[a])) for a, b in zip(np.r_[0, cuts], np.r_[cuts, len(lab)])
                    if lab[a] != labels.UNLABELLED]
        return out

    def summary(self) -> dict:
        """Frames by label, per source map and overall, and the recordings and performers."""
        out: dict = {}
        for m in self.meta:
            s = out.setdefault(m["map"], {"recordings": 0, "performers": set(), "walking": 0, "standing": 0,
                                          "unlabelled": 0})
            s["recordings"] += 1
            s["performers"].add(m["performer"])
            for k in ("walking", "standing", "unlabelled"):
                s[k] += m["labels"][k]
        return {k: {**v, "performers": len(v["performers"])} for k, v in out.items()}


def save(directory: str | Path, recordings: list[Recording]) -> Path:
    """Write ``recordings`` as a library directory (replacing its motion files whole)."""
    directory = Path(directory)
    pts = np.concatenate([r.points for r in recordings])
    root = pts[:, 11:13].mean(1)
    rel = np.round((pts - root[:, None]) * 1000)
    if np.abs(rel).max() > np.iinfo(np.int16).max:
        raise InputError(directory, FILE, "a joint lies more than 32 m from the pelvis", "check the map's scale")
    offsets = np.r_[0, np.cumsum([len(r.points) for r in recordings])]
    with replacing(directory / FILE, directory / META) as (npz, meta):
        with open(npz, "wb") as f:
            np.savez_compressed(f, root=np.round(root * 1000).astype(np.int32), points=rel.astype(np.int16),
                                labels=np.concatenate([r.labels for r in recordings]).astype(np.int8),
                                glitch=np.concatenate([r.glitch for r in recordings]), offsets=offsets)
        meta.write_text(json.dumps([r.meta for r in recordings], indent=1) + "\n")
    return directory


def bvh_files(directory: str | Path) -> list[Path]:
    """The .bvh files under ``directory`` (recursively), or the file itself."""
    d = Path(directory)
    if d.is_file():
        return [d]
    files = sorted(d.rglob("*.bvh")) + sorted(d.rglob("*.BVH"))
    if not files:
        raise InputError(d, "BVH", "no .bvh files here", "pass a directory of BVH files (searched recursively)")
    return files


def pick_map(b: bvh.Bvh, path) -> maps.JointMap:
    """The shipped map whose joints the file has (``--map auto``)."""
    for m in maps.MAPS.values():
        if all(j in b.names for j in [*m.joints.values(), m.head]):
            return m
    raise InputError(path, "HIERARCHY", f"fits no shipped map ({', '.join(maps.MAPS)}); joints {b.names[:8]}...",
                     "write a JSON joint map for this rig and pass --map <file>")


def import_bvh(sources: list, output: str | Path, map_spec: str = "auto", index: str | None = None) -> Library:
    """Convert every BVH file of ``sources`` and add them to the library at ``output`` (created if
    absent; a recording of the same name is replaced)."""
    out = Path(output)
    existing = Library(out).recordings() if (out / FILE).is_file() else []
    meta = read_index(index) if index else {}
    new = []
    for src in sources:
        for f in bvh_files(src):
            jmap = pick_map(bvh.read(f), f) if map_spec == "auto" else maps.load_map(map_spec)
            rec = convert(f, jmap, meta.get(f.name))
            rec.meta["name"] = re.sub(r"[^A-Za-z0-9_.-]", "_", rec.meta["name"])
            new.append(rec)
    names = {r.meta["name"] for r in new}
    save(out, [r for r in existing if r.meta["name"] not in names] + new)
    return Library(out)
