"""Sequences -> batches: the track sources (the ``data`` config group) and the Lightning
DataModule (``loader``)."""

from pedstate.data.datamodule import PoseDataModule
from pedstate.data.sources import JaadSource, SyntheticSource

__all__ = ["PoseDataModule", "JaadSource", "SyntheticSource"]
