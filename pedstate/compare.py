"""How the generated annotation boxes move, beside a real JAAD tree's:
``python -m pedstate.compare <JAAD> [--generated DIR] [--jaad-split high_visibility]``.

The box track is all a box-only model sees, so these numbers say how close its cues in the
generated data are to JAAD's: per motion state and box-height band, the mean per-frame change
of log width and log height, and the box centre's lateral motion and jerk in box heights. Only
runs of three consecutive frames with one label count.

``python -m pedstate.compare ../shared/JAAD`` prints both for the default dataset (generated
or reused in the cache, as ``python -m pedstate.synthetic`` makes it), ``--generated DIR`` for
another generated tree (the ``dataset:`` that ``python -m pedstate.synthetic`` printed); of JAAD
only the train and val videos count: the test set stays out of every choice made on the
generator. It reads both trees with the track source of training (``pedstate.data.JaadSource``),
which is why it is a command and not part of the generator: the data layer builds on the
generator, not the other way round.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from pedstate.cli import command
from pedstate.data.sources import JaadSource
from pedstate.locations import cache_dir
from pedstate.tracks.track import Track

HEIGHT_BANDS = ((60, 120), (120, 250), (250, 600))
MEASURES = ("|d log w|", "|d log h|", "|dx| / h", "|d2x| / h")
STATES = {1: "walking", 0: "standing"}


def frame_measures(track: Track) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(F, 4) measures at every frame i whose frames i-2..i are consecutive with one label,
    with those frames' label and box height."""
    b = track.boxes.astype(np.float64)
    if len(b) < 3:
        return np.zeros((0, len(MEASURES))), np.zeros(0, int), np.zeros(0)
    w, h = np.maximum(b[:, 2] - b[:, 0], 1.0), np.maximum(track.heights.astype(np.float64), 1.0)
    cx = (b[:, 0] + b[:, 2]) / 2
    lw, lh = np.log(w), np.log(h)
    m = np.column_stack([np.abs(np.diff(lw))[1:], np.abs(np.diff(lh))[1:],
                         np.abs(np.diff(cx))[1:] / h[2:], np.abs(np.diff(cx, 2)) / h[2:]])
    lab, fr = track.labels, track.frames
    keep = (lab[2:] == lab[1:-1]) & (lab[1:-1] == lab[:-2]) & (fr[2:] - fr[:-2] == 2) & np.isin(lab[2:], list(STATES))
    return m[keep], lab[2:][keep].astype(int), h[2:][keep]


def box_dynamics(tracks: list[Track], bands=HEIGHT_BANDS) -> dict:
    """{state: {"lo-hi px": {measure: mean, "frames": n}}} over the tracks' frames.

    Example:
        >>> box = np.array([[0, 0, 30 + 3 * (i % 2), 100] for i in range(5)], float)
        >>> t = Track("v", "p", np.arange(5), np.zeros((5, 17, 3)), box, np.ones(5, np.int64), np.zeros(5, bool))
        >>> d = box_dynamics([t], bands=((60, 120),))["walking"]["60-120 px"]
        >>> d["frames"], round(d["|d log w|"], 4), d["|d log h|"]
        (3, 0.0953, 0.0)
    """
    per = [frame_measures(t) for t in tracks]
    m = np.concatenate([p[0] for p in per]) if per else np.zeros((0, len(MEASURES)))
    lab = np.concatenate([p[1] for p in per]) if per else np.zeros(0, int)
    h = np.concatenate([p[2] for p in per]) if per else np.zeros(0)
    out = {}
    for code, state in STATES.items():
        out[state] = {}
        for lo, hi in bands:
            sel = (lab == code) & (h >= lo) & (h < hi)
            row = dict(zip(MEASURES, (m[sel].mean(0) if sel.any() else np.full(len(MEASURES), np.nan)).tolist()))
            out[state][f"{lo}-{hi} px"] = row | {"frames": int(sel.sum())}
    return out


def format_comparison(ours: dict, real: dict, names=("generated", "JAAD")) -> str:
    """One row per state, band and measure: the two values and their ratio."""
    lines = [f"{'state':<9} {'box height':<11} {'measure':<10} {names[0]:>10} {names[1]:>10} {'ratio':>6}"]
    for state in ours:
        for band, row in ours[state].items():
            other = real[state][band]
            lines.append(f"{state:<9} {band:<11} {'frames':<10} {row['frames']:>10d} {other['frames']:>10d}")
            for k in MEASURES:
                ratio = row[k] / other[k] if other[k] else float("nan")
                lines.append(f"{'':<9} {'':<11} {k:<10} {row[k]:>10.4f} {other[k]:>10.4f} {ratio:>6.2f}")
    return "\n".join(lines)


def compare_with_jaad(generated, jaad, split: str, cache) -> str:
    """The box dynamics of every video of the generated tree beside those of the train and val
    videos of ``split`` of the JAAD tree ``jaad``, as the command prints them."""
    ours = JaadSource(str(generated), subsets={"all": ["train", "val", "test"]}, cache_dir=str(cache)).load()["all"]
    real = JaadSource(str(jaad), split=split, subsets={"train+val": ["train", "val"]},
                      cache_dir=str(cache)).load()["train+val"]
    return (f"box dynamics, mean per frame (generated: all {len(ours)} tracks; JAAD {split}: "
            f"{len(real)} train+val tracks)\n{format_comparison(box_dynamics(ours), box_dynamics(real))}")


@command("compare", hydra=False)  # a wrong JAAD or generated path: one line, exit code 2
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m pedstate.compare", description=__doc__.split("\n\n")[0])
    ap.add_argument("jaad", help="a JAAD checkout (annotations/, split_ids/)")
    ap.add_argument("--generated", help="a generated tree (default: the default dataset, generated or reused)")
    ap.add_argument("--jaad-split", default="high_visibility", help="the split_ids/ of JAAD to read")
    a = ap.parse_args(argv)
    if a.generated is None:
        from pedstate.synthetic import generate

        a.generated = generate(cache_dir() / "synthetic")  # what a default training run uses
    print(f"generated: {a.generated}\n{compare_with_jaad(a.generated, a.jaad, a.jaad_split, cache_dir())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
