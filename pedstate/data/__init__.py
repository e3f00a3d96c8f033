"""Stage 4: track sources and the Lightning DataModule."""

from pedstate.data.datamodule import PoseDataModule
from pedstate.data.sources import JaadSource, SyntheticSource

__all__ = ["PoseDataModule", "JaadSource", "SyntheticSource"]
