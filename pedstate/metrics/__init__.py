"""Every score: per-frame metrics (``frame_metrics``), calibration, per-track transition latency
and flicker (``track_metrics``), and slices by box height and occlusion."""

from pedstate.metrics.frame_metrics import FrameMetrics, frame_metrics

__all__ = ["FrameMetrics", "frame_metrics"]
