# Without dynamic features: no time differences of distances or angles.
defaults:
  - all

groups: [position, distance, angle]
dynamic: false
