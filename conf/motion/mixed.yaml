# Four in five generated pedestrians move as recorded people (the motion library), the rest by the
# procedural models: real gait beside the procedural variety (the library's walking is 61 s of 6
# people). Measured on ../shared/realdev by view and under perturbation: half and half (0.5) read
# head-on walking from how wide the hips look, as the procedural walkers alone do; 0.8 does not.
library_fraction: 0.8
library: null  # null = the shipped library; or a directory from python -m pedstate.motion import
