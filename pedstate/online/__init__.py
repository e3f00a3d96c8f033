"""Stage 6: online estimation, one frame at a time for many pedestrians (no torch needed at run time).

``OnlineEstimator.from_checkpoint(path, backend="numpy"|"onnx"|"torch")`` or
``OnlineEstimator.from_export("model.onnx")`` (written by ``python -m pedstate.export``).
"""

from pedstate.online.estimator import BACKENDS, OnlineEstimator

__all__ = ["OnlineEstimator", "BACKENDS"]
