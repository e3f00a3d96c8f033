# Tracking-only baseline: the bounding-box track, no pose at all.
defaults:
  - all

groups: [box]
