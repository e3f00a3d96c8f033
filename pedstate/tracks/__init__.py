"""Stage 1: source files (annotations, pose-estimator output) -> tracks."""

from pedstate.tracks.track import STANDING, UNKNOWN, WALKING, Track

__all__ = ["Track", "WALKING", "STANDING", "UNKNOWN"]
