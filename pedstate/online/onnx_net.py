"""The network step in ONNX Runtime (the graph that ``pedstate.export`` writes): no torch at run time."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def session(model: str | Path | bytes, threads: int = 1):
    """An ONNX Runtime CPU session of a file or serialised model on ``threads`` threads, fully optimised."""
    import onnxruntime as ort

    opts = ort.SessionOptions()
    opts.intra_op_num_threads = opts.inter_op_num_threads = threads
    opts.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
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
