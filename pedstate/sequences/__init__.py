"""Stage 3: per-track features -> training windows and padded batches."""

from pedstate.sequences.batch import collate
from pedstate.sequences.windows import TrackFeatures, TrackDataset, WindowDataset, cut_windows

__all__ = ["TrackFeatures", "TrackDataset", "WindowDataset", "cut_windows", "collate"]
