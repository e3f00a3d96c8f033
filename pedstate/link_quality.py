"""How well linked tracks follow annotated pedestrians: fragments and identity switches.

``python -m pedstate.link_quality SAMPLE_DIR --annotations JAAD/annotations`` links the
OpenPose sample (one directory of per-frame files per JAAD video) twice, with the earlier greedy
frame-to-frame linking (``link_greedy``, its defaults) and with the assignment linking
(``link_detections``, its defaults), and prints one table.

Per frame, the linked detections are matched one-to-one to the annotated boxes of that frame
(every JAAD pedestrian, labels "pedestrian" and "ped") by ``linear_sum_assignment`` on IoU, at
least ``min_iou``. Then, per annotated pedestrian that some detection matched:
- fragments: how many different linked tracks it was matched to (1 is perfect);
- identity switches: how often its matched track changes from one matched frame to the next
  (as CLEAR-MOT counts them).
``mixed`` counts linked tracks matched to more than one pedestrian (a track that jumped).

``--labels OUT.csv`` also writes, for the assignment linking, the JAAD action of every linked
frame matched to a pedestrian annotated with one (``clip,track,frame,action``, tracks named as
``predict`` names them with the same linking settings): ``evaluate input=SAMPLE labels=OUT.csv``
then scores predict's own tracks on the annotated frames only, track starts included.

Example, with the OpenPose sample and a JAAD checkout beside this one::

    python -m pedstate.link_quality ../shared/JAAD_openpose_sample --annotations ../shared/JAAD/annotations
"""

from __future__ import annotations

import argparse
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
from scipy.optimize import linear_sum_assignment

from pedstate.cli import command
from pedstate.errors import InputError
from pedstate.tracks.jaad import parse_xml
from pedstate.tracks.matching import iou
from pedstate.rundir import write_text
from pedstate.tracks.track import LABELS, Track

PEDESTRIAN_LABELS = ("pedestrian", "ped")  # "people" marks groups, not one person


def annotated_boxes(xml_path: Path, first: int, last: int,
                    actions: dict | None = None) -> dict[str, dict[int, np.ndarray]]:
    """{pedestrian id: {frame: xyxy box}} of a JAAD annotation file, frames ``first..last``, visible
    in the image (``outside`` 0; occluded pedestrians included). ``actions``, where given, gets
    {(pedestrian id, frame): "walking" | "standing"} for the boxes annotated with an action."""
    if not xml_path.is_file():
        raise InputError(xml_path, "annotations", "not found", "pass --annotations <JAAD>/annotations")
    out: dict[str, dict[int, np.ndarray]] = {}
    for track in parse_xml(xml_path).iter("track"):
        if track.get("label") not in PEDESTRIAN_LABELS:
            continue
        for box in track.iter("box"):
            frame = int(box.get("frame"))
            if first <= frame <= last and box.get("outside") == "0":
                pid = box.findtext("attribute[@name='id']")
                out.setdefault(pid, {})[frame] = np.array([float(box.get(k)) for k in ("xtl", "ytl", "xbr", "ybr")])
                action = box.findtext("attribute[@name='action']")
                if actions is not None and action in LABELS:
                    actions[pid, frame] = action
    return out


def matches(tracks: list[Track], annotated: dict[str, dict[int, np.ndarray]],
            min_iou: float = 0.3) -> list[tuple[int, str, str]]:
    """(frame, linked track id, pedestrian id) of each detection matched, frame by frame and one
    to one, to an annotated box (``linear_sum_assignment`` on IoU, at least ``min_iou``)."""
    dets = defaultdict(list)  # frame -> [(track id, box)]
    for t in tracks:
        for f, b in zip(t.frames.tolist(), t.boxes):
            dets[f].append((t.track_id, b))
    out = []
    for frame, here in dets.items():
        peds = [(pid, boxes[frame]) for pid, boxes in annotated.items() if frame in boxes]
        if not peds:
            continue
        overlap = iou(np.stack([b for _, b in here]).astype(np.float64), np.stack([b for _, b in peds]))
        for r, c in zip(*linear_sum_assignment(overlap, maximize=True)):
            if overlap[r, c] >= min_iou:
                out.append((frame, here[r][0], peds[c][0]))
    return out


def score_linking(tracks: list[Track], annotated: dict[str, dict[int, np.ndarray]], min_iou: float = 0.3,
                  found: list | None = None) -> dict:
    """Fragments per annotated pedestrian, identity switches and mixed tracks (see the module).

    Example: one pedestrian, linked as two tracks (a break at frame 3): 2 fragments, 1 switch.
        >>> box = np.array([0, 0, 10, 20], np.float32)
        >>> def tr(i, frames):
        ...     n = len(frames)
        ...     return Track("v", str(i), frames, np.zeros((n, 17, 3)), np.tile(box, (n, 1)), -np.ones(n), np.ones(n, bool))
        >>> s = score_linking([tr(0, [0, 1, 2]), tr(1, [3, 4])], {"p": {f: box for f in range(5)}})
        >>> s["fragments_per_pedestrian"], s["identity_switches"], s["mixed_tracks"]
        (2.0, 1, 0)
    """
    matched = defaultdict(list)  # pedestrian -> [(frame, track id)]
    found = matches(tracks, annotated, min_iou) if found is None else found  # ``matches``' pairs, where known
    for frame, tid, pid in found:
        matched[pid].append((frame, tid))
    fragments, switches, peds_of_track = [], 0, defaultdict(set)
    for pid, pairs in matched.items():
        ids = [tid for _, tid in sorted(pairs)]
        fragments.append(len(set(ids)))
        switches += sum(a != b for a, b in zip(ids, ids[1:]))
        for tid in ids:
            peds_of_track[tid].add(pid)
    return {"linked_tracks": len(tracks), "annotated_pedestrians": len(annotated),
            "matched_pedestrians": len(matched), "detections": sum(len(t.frames) for t in tracks),
            "matched_detections": len(found),
            "fragments_per_pedestrian": float(np.mean(fragments)) if fragments else float("nan"),
            "fragments": int(sum(fragments)), "identity_switches": int(switches),
            "mixed_tracks": sum(len(p) > 1 for p in peds_of_track.values()),
            "unmatched_tracks": len(tracks) - len(peds_of_track)}


def compare(sample: Path, annotations: Path, min_iou: float = 0.3, labels: list | None = None,
            **linking) -> list[dict]:
    """One row per video of ``sample`` and linker (greedy before, assignment after, with
    ``linking`` keyword arguments of ``link_detections``), then totals. ``labels``, where given,
    gets a (video, track, frame, action) row per assignment-linked frame matched to an annotated
    action."""
    from functools import partial

    from pedstate.tracks.greedy_linking import link_greedy
    from pedstate.tracks.linking import link_detections
    from pedstate.tracks.openpose import read_openpose

    if not Path(sample).is_dir():
        raise InputError(sample, "sample", "no such directory", "pass the JAAD_openpose_sample path")
    videos = sorted(d for d in Path(sample).iterdir() if d.is_dir())
    if not videos:
        raise InputError(sample, "sample", "no per-video OpenPose directories", "pass the JAAD_openpose_sample path")
    rows = []
    for linker, link in (("greedy", link_greedy), ("assignment", partial(link_detections, **linking))):
        for video in videos:
            detections = read_openpose(video, {})
            frames = [d.frame for d in detections]
            actions: dict = {}
            annotated = annotated_boxes(Path(annotations) / f"{video.name}.xml", min(frames), max(frames), actions)
            tracks = link(detections, video=video.name)
            found = matches(tracks, annotated, min_iou)
            if labels is not None and linker == "assignment":
                labels += [(video.name, tid, frame, actions[pid, frame]) for frame, tid, pid in found
                           if (pid, frame) in actions]
            rows.append({"linker": linker, "video": video.name, "frames": f"{min(frames)}-{max(frames)}",
                         **score_linking(tracks, annotated, min_iou, found)})
        mine = [r for r in rows if r["linker"] == linker]
        total = {k: sum(r[k] for r in mine) for k in mine[0] if isinstance(mine[0][k], int)}
        total["fragments_per_pedestrian"] = total["fragments"] / max(total["matched_pedestrians"], 1)
        rows.append({"linker": linker, "video": "all", "frames": "", **total})
    return rows


COLUMNS = (("linker", "linking"), ("video", "video"), ("frames", "frames"), ("linked_tracks", "linked tracks"),
           ("annotated_pedestrians", "annotated pedestrians"), ("matched_pedestrians", "matched"),
           ("fragments_per_pedestrian", "fragments per matched pedestrian"),
           ("identity_switches", "identity switches"), ("mixed_tracks", "tracks on 2+ pedestrians"),
           ("matched_detections", "matched detections"), ("detections", "detections"))


def markdown(rows: list[dict]) -> str:
    cell = lambda v: f"{v:.2f}" if isinstance(v, float) else str(v)  # noqa: E731
    lines = ["| " + " | ".join(name for _, name in COLUMNS) + " |", "|" + " --- |" * len(COLUMNS)]
    lines += ["| " + " | ".join(cell(r[k]) for k, _ in COLUMNS) + " |" for r in rows]
    return "\n".join(lines)


@command("link_quality", hydra=False)  # a missing sample or annotation file: one line, exit code 2
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m pedstate.link_quality", description=__doc__.split("\n")[0])
    ap.add_argument("sample", help="directory of per-video OpenPose directories named like the JAAD videos, "
                    "e.g. JAAD_openpose_sample")
    ap.add_argument("--annotations", required=True, help="JAAD's annotations/ directory")
    ap.add_argument("--min-iou", type=float, default=0.3, help="IoU a detection needs to match an annotated box")
    ap.add_argument("--max-gap", type=int, default=12, help="link_detections: frames a track may go undetected")
    ap.add_argument("--min-similarity", type=float, default=0.3, help="link_detections: similarity a pair needs")
    ap.add_argument("--iou-weight", type=float, default=0.5, help="link_detections: weight of IoU against OKS")
    ap.add_argument("--labels", type=Path, help="also write the annotated actions of the linked frames as a "
                    "clip,track,frame,action CSV, for evaluate input=<sample> labels=<this file>")
    args = ap.parse_args(argv)
    linking = {"max_gap": args.max_gap, "min_similarity": args.min_similarity, "iou_weight": args.iou_weight}
    if args.labels is not None and Path(args.sample).resolve() in args.labels.resolve().parents:
        raise InputError(args.labels, "--labels", "is inside the sample, whose files it could replace",
                         "pass --labels <a .csv path outside the sample directory>")
    labels = [] if args.labels is not None else None
    print(markdown(compare(Path(args.sample), Path(args.annotations), args.min_iou, labels, **linking)))
    if labels is not None:
        rows = [",".join(map(str, row)) for row in sorted(labels, key=lambda r: (r[0], int(r[1]), r[2]))]
        write_text(args.labels, "\n".join(["clip,track,frame,action", *rows]) + "\n", key="--labels")
        print(f"wrote {len(rows)} labelled frames of {len({r[:2] for r in labels})} linked tracks to {args.labels}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
