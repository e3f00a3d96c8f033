"""Source files -> tracks: JAAD annotations, AlphaPose / OpenPose / COCO readers (``detections``
holds what they share), poses matched to annotated tracks, detections linked into tracks."""

from pedstate.tracks.track import STANDING, UNKNOWN, WALKING, Track

__all__ = ["Track", "WALKING", "STANDING", "UNKNOWN"]
