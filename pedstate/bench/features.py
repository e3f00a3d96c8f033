"""Feature extraction speed: the vectorised path against a straightforward per-frame loop.

Both compute the paper's four pose groups (position, distance, angle, angle_dynamic) on
the same JAAD-length tracks, one thread (NumPy's element-wise loops do not thread). The loop
is ``pedstate.features.reference.per_frame_extract``, also the tests' reference.
"""

from __future__ import annotations

from pedstate.bench.timing import load_average, timed
from pedstate.features import FeatureConfig, extract
from pedstate.features.groups import extract_many
from pedstate.features.reference import per_frame_extract
from pedstate.synthetic.workload import gait_tracks

TARGET_FPS = 1e6


# The terminal table's columns (the JSON has every figure).
TABLE_COLUMNS = ("case", "frames_per_s", "wall_frames_per_s", "speedup_of_vectorised")


def run(quick: bool = False) -> list[dict]:
    cfg = FeatureConfig()  # the paper's four pose groups, dynamic
    tracks = gait_tracks(20_000 if quick else 100_000, seed=1)
    frames = sum(len(t) for t in tracks)
    ref_tracks = tracks[: max(1, len(tracks) // (10 if quick else 5))]
    ref_frames = sum(len(t) for t in ref_tracks)
    load = load_average()
    cases = {
        "vectorised, tracks batched (extract_many)": (lambda: extract_many(tracks, cfg), frames, 7),
        "vectorised, one call per track (extract)": (lambda: [extract(t, cfg) for t in tracks], frames, 5),
        "per-frame Python loop (reference)": (lambda: [per_frame_extract(t, cfg) for t in ref_tracks], ref_frames, 1),
    }
    rows = []
    for case, (fn, n, repeats) in cases.items():
        t = timed(fn, repeats=repeats, warmup=1 if repeats > 1 else 0)
        rows.append({"case": f"features: {case}", "frames": n, "threads": 1,
                     "frames_per_s": n / t["cpu_s"], "wall_frames_per_s": n / t["wall_s"], "load_avg": load})
    fast, ref = rows[0]["frames_per_s"], rows[-1]["frames_per_s"]
    rows[0].update(target=">= 1M frames/s (CPU time, one core)", met=fast >= TARGET_FPS)
    rows[-1]["speedup_of_vectorised"] = fast / ref
    return rows
