"""The network step in ONNX Runtime (the graph that ``pedstate.export`` writes): no torch at run time."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def session(model: str | Path | bytes, threads: int = 1, optimised_to: str | Path | None = None):
    """An ONNX Runtime CPU session of a file or serialised model on ``threads`` threads, fully
    optimised; ``optimised_to``: also write the optimised model there."""
    import onnxruntime as ort

    opts = ort.SessionOptions()
    opts.intra_op_num_threads = opts.inter_op_num_threads = threads
    opts.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    if optimised_to is not None:
        opts.optimized_model_filepath = str(optimised_to)
        opts.log_severity_level = 3  # not the note that this file is for this machine only: it is read once here
    return ort.InferenceSession(model if isinstance(model, bytes) else str(model), opts,
                                providers=["CPUExecutionProvider"])


class OnnxNet:
    """ONNX Runtime on one thread (``threads``), inputs ``features`` (N, D) and ``state`` (N, S)."""

    name = "onnx"

    def __init__(self, model: str | Path | bytes, threads: int = 1):
        self.session = session(model, threads)
        self.state_size = self.session.get_inputs()[1].shape[1]

    def step(self, x: np.ndarray, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        p, new = self.session.run(None, {"features": x, "state": state})
        return p, new


def optimised_nodes(model: str | Path | bytes) -> int:
    """The number of nodes ONNX Runtime runs for ``model`` after its full optimisation: at a few rows
    a run's cost is mostly per node (``python -m pedstate.bench --only online`` times both)."""
    import tempfile

    import onnx

    with tempfile.TemporaryDirectory() as folder:
        session(model, optimised_to=Path(folder) / "optimised.onnx")
        return len(onnx.load(Path(folder) / "optimised.onnx").graph.node)


def floor_graph(state_size: int, history_size: int) -> bytes:
    """A graph with the frame graph's inputs and outputs and one node per output (a sum of the
    keypoints, the state and history negated): what ONNX Runtime costs per run before any feature.

    >>> import onnxruntime as ort
    >>> s = ort.InferenceSession(floor_graph(4, 2), providers=["CPUExecutionProvider"])
    >>> [o.name for o in s.get_outputs()]
    ['p_walking', 'state_out', 'history_out']
    """
    from onnx import TensorProto, helper, numpy_helper

    f32, f64 = TensorProto.FLOAT, TensorProto.DOUBLE
    graph = helper.make_graph(
        [helper.make_node("ReduceSum", ["keypoints", "axes"], ["p_walking"], keepdims=0),
         helper.make_node("Neg", ["state"], ["state_out"]), helper.make_node("Neg", ["history"], ["history_out"])],
        "floor",
        [helper.make_tensor_value_info("keypoints", f32, ["n", 17, 3]),
         helper.make_tensor_value_info("state", f32, ["n", state_size]),
         helper.make_tensor_value_info("history", f64, ["n", history_size])],
        [helper.make_tensor_value_info("p_walking", f32, ["n"]),
         helper.make_tensor_value_info("state_out", f32, ["n", state_size]),
         helper.make_tensor_value_info("history_out", f64, ["n", history_size])],
        [numpy_helper.from_array(np.array([1, 2], np.int64), "axes")])
    return helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)]).SerializeToString()
