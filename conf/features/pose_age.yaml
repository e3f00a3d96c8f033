# pose_scale's groups and age: a track's first frame, and its frames since (up to 30). At a track's first frames
# every time difference is 0, which looks like a still body; age says there is no history yet.
defaults:
  - all

groups: [position, distance, angle, angle_dynamic, scale, age]
