# The four pose groups and the box group side by side.
defaults:
  - all

groups: [position, distance, angle, angle_dynamic, box]
