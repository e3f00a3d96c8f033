"""Walking/standing per frame from AlphaPose output with the exported frame graph alone.

Needs onnxruntime and numpy only (no pedstate): the loop a C++ or TensorRT user writes, in Python.

    python examples/run_graph.py pedstate/pretrained/model.onnx clip.json [clip2.json ...] --output preds.csv
    python examples/run_graph.py model.onnx clip.json --compare predict.csv   # to 1e-5 of `pedstate.predict`

Per frame, for the N tracks seen in it: gather each track's carried rows (zeros for a new track),
run the graph once, keep the rows it returns. A track unseen for more than ``--max-age`` frames is
forgotten (its id starts afresh). The input is AlphaPose's results list with tracker ids (``idx``),
frames numbered by ``image_id`` ("000012.jpg" or 12); malformed files are refused, naming the entry.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import re
import sys

import numpy as np
import onnxruntime as ort

MAX_COORD = 1e6  # pixels: coordinates beyond any image are clipped (as pedstate does)


def read_alphapose(path: str) -> dict:
    """{track id: {frame: (keypoints (17, 3) float32, box xyxy (4,) float32, score)}}, the best-scoring
    detection where a track has two in one frame."""
    with open(path) as f:
        items = json.load(f)
    tracks: dict = {}
    for i, item in enumerate(items):
        try:
            image_id, idx = item["image_id"], item["idx"]
            idx = idx[0] if isinstance(idx, list) else idx
            frame = image_id if isinstance(image_id, int) else int(re.findall(r"\d+", os.path.basename(image_id))[0])
            kp = np.asarray(item["keypoints"], np.float32).reshape(17, 3)
            x, y, w, h = (float(v) for v in item["box"])
        except (KeyError, TypeError, ValueError, IndexError) as err:
            sys.exit(f"{path}: detection {i}: not an AlphaPose entry with image_id, idx, keypoints, box ({err})")
        if not isinstance(idx, int) or idx < 0:  # no tracker ran: pedstate.predict links such detections itself
            sys.exit(f"{path}: detection {i}: idx {idx!r} is not a tracker's track id (an integer >= 0)")
        bad = ~np.isfinite(kp).all(axis=1)  # a joint with a non-finite value is missing
        kp[bad] = 0.0
        kp[:, :2] = np.clip(kp[:, :2], -MAX_COORD, MAX_COORD)
        kp[:, 2] = np.clip(kp[:, 2], 0.0, 1.0)
        box = np.array([x, y, x + w, y + h], np.float64).astype(np.float32)
        score = float(item.get("score", 1.0))
        best = tracks.setdefault(int(idx), {}).get(frame)
        if best is None or score > best[2]:
            tracks[int(idx)][frame] = (kp, box, score)
    return tracks


class FrameGraph:
    """The graph on one thread, and each track's carried rows."""

    def __init__(self, model: str, max_age: int, image_width: float):
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = opts.inter_op_num_threads = 1
        self.session = ort.InferenceSession(model, opts, providers=["CPUExecutionProvider"])
        shapes = {i.name: i.shape for i in self.session.get_inputs()}
        self.inputs = list(shapes)
        self.S = shapes["state"][1]
        self.K = shapes["history"][1] if "history" in shapes else 0
        self.outputs = [o.name for o in self.session.get_outputs()]
        self.max_age, self.image_width = max_age, image_width
        self.carried: dict = {}  # track id -> [state row, history row, last frame seen]

    def reset(self) -> None:
        self.carried.clear()

    def step(self, frame: int, ids: list, keypoints: np.ndarray, boxes: np.ndarray) -> np.ndarray:
        """keypoints (N, 17, 3), boxes (N, 4) of tracks ``ids`` in ``frame`` -> p_walking (N,)."""
        n = len(ids)
        state, history = np.zeros((n, self.S), np.float32), np.zeros((n, self.K), np.float64)
        for i, t in enumerate(ids):
            held = self.carried.get(t)
            if held is not None and frame - held[2] <= self.max_age:  # else: a new track, zero rows
                state[i], history[i] = held[0], held[1]
        feed = {"keypoints": keypoints, "boxes": boxes, "ego": np.full(n, -1, np.int64),  # ego state unknown
                "image_width": np.array([self.image_width], np.float64), "state": state, "history": history}
        out = dict(zip(self.outputs, self.session.run(None, {k: feed[k] for k in self.inputs})))
        new_history = out.get("history_out", history)
        for i, t in enumerate(ids):
            self.carried[t] = [out["state_out"][i], new_history[i], frame]
        return out["p_walking"]


def predict_clip(graph: FrameGraph, tracks: dict) -> dict:
    """{(track, frame): p_walking} for a clip, frame by frame."""
    graph.reset()
    frames = sorted({f for per in tracks.values() for f in per})
    out = {}
    for f in frames:
        ids = [t for t in sorted(tracks) if f in tracks[t]]
        kp = np.stack([tracks[t][f][0] for t in ids])
        boxes = np.stack([tracks[t][f][1] for t in ids])
        for t, p in zip(ids, graph.step(f, ids, kp, boxes)):
            out[(t, f)] = float(p)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model", help="model.onnx written by python -m pedstate.export")
    ap.add_argument("clips", nargs="+", help="AlphaPose results JSON files (a clip each, named by its stem)")
    ap.add_argument("--output", help="write clip,track,frame,p_walking here")
    ap.add_argument("--compare", help="a CSV of python -m pedstate.predict on the same clips: report the difference")
    ap.add_argument("--tolerance", type=float, default=1e-5, help="with --compare: the largest difference allowed")
    ap.add_argument("--max-age", type=int, default=30, help="frames a track may go unseen (predict's max_age)")
    ap.add_argument("--image-width", type=float, default=1920.0,
                    help="the camera image's width (the box and drift groups)")
    args = ap.parse_args(argv)
    graph = FrameGraph(args.model, args.max_age, args.image_width)
    rows = {}
    for path in args.clips:
        clip = os.path.splitext(os.path.basename(path))[0]
        rows.update({(clip, str(t), f): p for (t, f), p in predict_clip(graph, read_alphapose(path)).items()})
    if args.output:
        tmp = args.output + ".tmp"  # written whole, then renamed
        with open(tmp, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["clip", "track", "frame", "p_walking"])
            w.writerows([c, t, fr, f"{p:.6f}"] for (c, t, fr), p in sorted(rows.items()))
        os.replace(tmp, args.output)
    print(f"{len(rows)} rows from {len(args.clips)} clip(s)")
    if args.compare:
        with open(args.compare) as f:
            ref = {(r["clip"], r["track"], int(r["frame"])): float(r["p_walking"]) for r in csv.DictReader(f)}
        ref = {k: v for k, v in ref.items() if k[0] in {c for c, _, _ in rows}}
        if set(ref) != set(rows):
            print(f"rows differ: {len(set(ref) - set(rows))} only in {args.compare}, {len(set(rows) - set(ref))} only here")
            return 1
        # predict writes 6 decimals: up to 5e-7 of the difference is its rounding
        worst = max(abs(rows[k] - ref[k]) for k in ref)
        print(f"max |p_walking - predict| = {worst:.2e} over {len(ref)} rows (tolerance {args.tolerance:g})")
        return 0 if worst <= args.tolerance else 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
