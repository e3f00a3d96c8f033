"""Per-track features -> training windows and padded batches (``on_disk``: the same features
memory-mapped, for data larger than RAM)."""

from pedstate.sequences.batch import collate
from pedstate.sequences.windows import TrackDataset, TrackFeatures, WindowDataset, cut_windows

__all__ = ["TrackFeatures", "TrackDataset", "WindowDataset", "cut_windows", "collate"]
