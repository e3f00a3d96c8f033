"""Stage 2: tracks -> per-frame feature groups (vectorised over whole tracks)."""

from pedstate.features.groups import FeatureConfig, extract, group_dims

__all__ = ["FeatureConfig", "extract", "group_dims"]
