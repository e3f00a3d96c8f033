# pose_scale's groups and the relative ones: the position and distance values minus their running mean
# (about a second's memory). A body's build and stance are a static offset of those values, so they cancel
# and the motion about them remains.
defaults:
  - all

groups: [position, distance, angle, angle_dynamic, scale, relative, relative_distance]
