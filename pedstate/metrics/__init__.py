"""Stage 7: per-frame metrics over real, labelled frames."""

from pedstate.metrics.frame_metrics import FrameMetrics, frame_metrics

__all__ = ["FrameMetrics", "frame_metrics"]
