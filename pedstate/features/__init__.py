"""Tracks -> per-frame feature groups (vectorised over whole tracks; ``pedstate.online``
computes the same one frame at a time)."""

from pedstate.features.groups import FeatureConfig, extract, group_dims

__all__ = ["FeatureConfig", "extract", "group_dims"]
