"""JAAD annotation parsing: cold (parse all XML, write the cache) and warm (load the cache).

Reads the JAAD checkout at $PEDSTATE_JAAD, else ../shared/JAAD beside the repository;
single process (parsing is not threaded). ``--quick`` parses the first 40 videos.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

from pedstate.tracks.jaad import read_videos

ROOT = Path(__file__).resolve().parents[2]


def jaad_root() -> Path:
    return Path(os.environ.get("PEDSTATE_JAAD", ROOT.parent / "shared" / "JAAD"))


def run(quick: bool = False) -> list[dict]:
    root = jaad_root()
    if not (root / "annotations").is_dir():
        return [{"case": "jaad parse", "note": f"skipped: no JAAD checkout at {root} (set PEDSTATE_JAAD)"}]
    videos = sorted(p.stem for p in (root / "annotations").glob("*.xml"))[: 40 if quick else None]
    mb = sum((root / "annotations" / f"{v}.xml").stat().st_size for v in videos) / 2**20
    with tempfile.TemporaryDirectory() as cache:
        t0 = time.perf_counter()
        tracks, _ = read_videos(root, videos, cache_dir=cache)
        cold = time.perf_counter() - t0
        warm = []
        for _ in range(3):
            t0 = time.perf_counter()
            again, _ = read_videos(root, videos, cache_dir=cache, progress=False)
            warm.append(time.perf_counter() - t0)
        assert len(again) == len(tracks)
    boxes = sum(len(t) for t in tracks)
    scale = 346 / len(videos)  # the targets are for the whole of JAAD
    return [
        {"case": "jaad parse cold", "files": len(videos), "MB": round(mb, 1), "tracks": len(tracks), "boxes": boxes,
         "seconds": round(cold, 2), "target": "< 20 s for 346 files", "met": cold * scale < 20},
        {"case": "jaad parse warm (cache)", "files": len(videos), "seconds": round(sorted(warm)[1], 3),
         "target": "< 1 s for 346 files", "met": sorted(warm)[1] * scale < 1},
    ]  # fmt: skip
