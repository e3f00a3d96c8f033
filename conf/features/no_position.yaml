defaults:
  - all

groups: [distance, angle, angle_dynamic]
