# Without the static and dynamic angle groups.
defaults:
  - all

groups: [position, distance]
