"""Synthetic pedestrians: the embedded default dataset, written in JAAD + AlphaPose formats.

A physics- and biomechanics-driven simulation (articulated skeleton, normative gait, standing
behaviour, busy arms, walk/stand transitions, dashcam ego-motion, detector noise and occlusion)
whose output goes through the same loaders as real data. See docs/synthetic.md.
"""

from pedstate.synthetic.dataset import DEFAULTS, GENERATOR_VERSION, NUM_VIDEOS, generate
from pedstate.synthetic.figure import plot_samples
from pedstate.synthetic.stats import dataset_stats, format_stats

__all__ = ["generate", "dataset_stats", "format_stats", "plot_samples", "GENERATOR_VERSION", "DEFAULTS", "NUM_VIDEOS"]
