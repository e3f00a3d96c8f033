# Half the generated pedestrians move as recorded people (the motion library), half by the
# procedural models: real gait beside the procedural variety (the library's walking is 60 s of 6 people).
library_fraction: 0.5
library: null  # null = the shipped library; or a directory from python -m pedstate.motion import
