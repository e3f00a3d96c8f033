defaults:
  - all

groups: [position, angle, angle_dynamic]
