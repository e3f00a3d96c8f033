"""A trained model exported for deployment (``python -m pedstate.export ckpt_path=... [output=model.onnx]``).

Writes three files side by side, enough to run ``OnlineEstimator.from_export`` without torch:
  model.onnx   the frame graph (``frame_graph``): one frame for N pedestrians, keypoints (N, 17, 3)
               [boxes (N, 4), ego (N,), image_width (1,)], state (N, S), history (N, K) ->
               p_walking (N,), state_out (N, S), history_out (N, K): features and network in one graph
  model.json   feature configuration, network configuration, group order, the graph's inputs and
               the history row's layout
  model.npz    the weights folded for the NumPy and compiled backends (BatchNorm in the Linear, fused gates)
then checks the NumPy step against the torch step on random inputs, and the frame graph against the
torch-backed ``OnlineEstimator`` on a generated stream with births, deaths and gaps.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict
from pathlib import Path

import numpy as np

from pedstate.atomic import replacing
from pedstate.errors import InputError


def export(ckpt_path: str | Path, output: str | Path = "model.onnx", opset: int = 17,
           tolerance: float = 1e-5) -> dict:
    """Write model.onnx/.json/.npz; returns the JSON metadata (with the self-check's differences)."""
    from pedstate.model.checkpoint import load_checkpoint
    from pedstate.online import frame_graph
    from pedstate.online.estimator import FORMAT
    from pedstate.online.graph_net import GraphNet
    from pedstate.online.numpy_net import NumpyNet
    from pedstate.online.step import TorchBackend, fold_weights, state_size

    net, features, _ = load_checkpoint(ckpt_path)  # refuses non-finite weights, naming the tensor
    out = Path(output)
    if out.suffix != ".onnx":
        raise InputError(output, "output", "the model file must end in .onnx", "pass output=<name>.onnx")
    meta_path, npz_path = out.with_suffix(".json"), out.with_suffix(".npz")
    weights = fold_weights(net)
    dims = net.config.group_dims
    starts = np.cumsum([0, *dims.values()])
    S = state_size(net.hparams())
    # All three files are written to temporary names and checked; only then renamed together, so
    # a failure leaves an earlier export whole, never a mix of old and new files.
    with replacing(out, npz_path, meta_path) as (onnx_tmp, npz_tmp, meta_tmp):
        graph = frame_graph.FrameStep(net, features)
        onnx_tmp.write_bytes(frame_graph.step_to_onnx(graph, opset))
        with open(npz_tmp, "wb") as f:  # a file object: np.savez would append .npz to a name
            np.savez(f, rnn=np.array(net.config.rnn), **weights)
        meta = {
            "format": FORMAT, "checkpoint": str(ckpt_path), "features": asdict(features),
            "net": net.hparams(), "groups": list(dims),
            "columns": {g: [int(a), int(b)] for g, a, b in zip(dims, starts[:-1], starts[1:])},
            "inputs": {k: GRAPH_INPUTS[k](S, graph.history_size) for k in graph.inputs},
            "outputs": {"p_walking": ["n"], "state_out": ["n", S],
                        **({"history_out": ["n", graph.history_size]} if graph.history_size else {})},
            "state_layout": "per pedestrian: h of layers 0..L-1, then c of layers 0..L-1 for an LSTM",
            "history_layout": {name: [a, b] for name, a, b in graph.layout},
            "new_track": "state and history rows of zeros; afterwards the rows the graph returned",
            "numpy_weights": npz_path.name,
            # P(walking) = sigmoid(logit / temperature), fitted on validation frames (1.0: none); the
            # .onnx graph divides by it and the .npz head weights are divided by it already
            "temperature": float(net.temperature),
            # what from_export checks: these files belong together (no mix of two exports)
            "sha256": {out.name: file_hash(onnx_tmp), npz_path.name: file_hash(npz_tmp)},
        }
        meta["check"] = check(TorchBackend(net), {"numpy": NumpyNet(weights, net.config.rnn)}, int(starts[-1]), S,
                              tolerance)
        meta["check"]["onnx"] = check_graph(net, features, GraphNet(onnx_tmp), tolerance)
        meta_tmp.write_text(json.dumps(meta, indent=2))
    return meta


GRAPH_INPUTS = {"keypoints": lambda S, K: ["n", 17, 3], "boxes": lambda S, K: ["n", 4], "ego": lambda S, K: ["n"],
                "image_width": lambda S, K: [1], "state": lambda S, K: ["n", S], "history": lambda S, K: ["n", K]}


def check_graph(net, features, graph, tolerance: float, frames: int = 60, n: int = 5) -> float:
    """Max |p_walking difference| of the frame graph to the torch-backed ``OnlineEstimator`` on a
    generated stream (tracks appear, vanish for a while and come back); raises above tolerance."""
    from pedstate.online.estimator import OnlineEstimator
    from pedstate.online.sample import walking_poses
    from pedstate.online.step import TorchBackend

    kp, boxes = walking_poses(n, frames)
    present = np.random.default_rng(1).random((frames, n)) < 0.7
    ref, est = (OnlineEstimator(b, features, list(net.config.group_dims), max_age=4) for b in (TorchBackend(net), graph))
    worst = 0.0
    for f in range(frames):
        ids, m = np.flatnonzero(present[f]), present[f]
        a, b = (e.update_arrays(f, ids, kp[f][m], boxes[f][m]) for e in (ref, est))
        worst = max(worst, float(np.abs(a - b).max(initial=0.0)))
    if not worst <= tolerance:
        raise InputError("config", "tolerance",
                         f"exported frame graph differs from torch by {worst:.2e} > tolerance={tolerance}",
                         "check the checkpoint, or raise tolerance=")
    return worst


def file_hash(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def check(reference, backends: dict, D: int, S: int, tolerance: float, n: int = 64) -> dict:
    """Max |difference| of p_walking and state to the reference on random inputs; raises above tolerance."""
    rng = np.random.default_rng(0)
    x, s = rng.normal(size=(n, D)).astype(np.float32), rng.normal(0, 0.5, (n, S)).astype(np.float32)
    p_ref, s_ref = reference.step(x, s)
    diffs = {}
    if not (np.isfinite(p_ref).all() and np.isfinite(s_ref).all()):
        raise InputError("checkpoint", "weights",
                         "the model's own outputs are not finite on the self-check's inputs: nothing to export",
                         "export a checkpoint of a run that trained well")
    for name, b in backends.items():
        p, st = b.step(x, s)
        diffs[name] = float(max(np.abs(p - p_ref).max(), np.abs(st - s_ref).max()))
        if not diffs[name] <= tolerance:  # written so that NaN fails too
            raise InputError("config", "tolerance",
                             f"exported {name} backend differs from torch by {diffs[name]:.2e} > tolerance={tolerance}",
                             "check the checkpoint, or raise tolerance=")
    return diffs
