# pose_scale's groups and drift: how fast the body moves across the image, less the car's own forward flow,
# per body length. A walker whose two legs the pose estimator draws on one still moves across the image; the
# car's turning is not removed, so this is evidence to weigh, not a verdict.
defaults:
  - all

groups: [position, distance, angle, angle_dynamic, scale, drift]
