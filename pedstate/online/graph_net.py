"""The frame graph (``frame_graph``, what ``pedstate.export`` writes as model.onnx) in ONNX Runtime:
features and network in one call, no torch and no numba at run time."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pedstate.errors import InputError


class GraphNet:
    """ONNX Runtime on ``threads`` threads; ``run`` feeds the inputs the graph has.

    ``frame_graph = True`` tells ``OnlineEstimator`` to pass keypoints and boxes instead of features.
    """

    name = "graph"
    frame_graph = True

    def __init__(self, model: str | Path | bytes, threads: int = 1):
        from pedstate.online.onnx_net import session

        self.session = session(model, threads)
        shapes = {i.name: i.shape for i in self.session.get_inputs()}
        if "state" not in shapes or "features" in shapes:
            raise InputError(model if isinstance(model, (str, Path)) else "model", "inputs",
                             "not a frame graph (inputs keypoints/boxes, state, history)",
                             "export it again with python -m pedstate.export")
        self.inputs = list(shapes)
        self.state_size = shapes["state"][1]
        self.history_size = shapes["history"][1] if "history" in shapes else 0
        self.outputs = ["p_walking", "state_out", "history_out"][:3 if self.history_size else 2]
        self.pose, self.box, self.width = "keypoints" in shapes, "boxes" in shapes, "image_width" in shapes
        self._width = {}

    def run(self, keypoints, boxes, ego, state, history, image_width: float):
        """One frame: returns p_walking (N,), state_out (N, S), history_out (N, K).

        Only the graph's inputs are passed (``None`` for the others is fine); ``ego`` None is unknown (-1)."""
        feed = {"state": state}  # built per call from what the graph reads: it pays per run, not per input
        if self.pose:
            feed["keypoints"] = keypoints
        if self.width:  # the box and drift groups read it
            if image_width not in self._width:
                self._width[image_width] = np.array([image_width], np.float64)
            feed["image_width"] = self._width[image_width]
        if self.box:
            feed["boxes"] = boxes
            feed["ego"] = np.full(len(state), -1, np.int64) if ego is None else np.asarray(ego, np.int64)
        if self.history_size:
            feed["history"] = history
        out = self.session.run(self.outputs, feed)
        return out[0], out[1], out[2] if self.history_size else history
