"""Online estimation, one frame at a time for many pedestrians (no torch needed at run time), and
its export (``export``: ONNX + NumPy weights).

``OnlineEstimator.from_checkpoint(path, backend="auto"|"fast"|"numpy"|"onnx"|"torch")`` or
``OnlineEstimator.from_export("model.onnx", backend=...)`` (written by ``python -m pedstate.export``);
``auto`` is ``fast`` (compiled kernels, needs numba) where numba imports, else ``numpy``; for an export,
``onnx``: the frame graph (``frame_graph``), features and network in one ONNX graph.
"""

from pedstate.online.estimator import BACKENDS, OnlineEstimator, default_backend

__all__ = ["OnlineEstimator", "BACKENDS", "default_backend"]
