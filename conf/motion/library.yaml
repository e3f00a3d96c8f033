# Every generated pedestrian moves as a recorded person of the motion library does (pedstate.synthetic.filmed):
# real walks and standing on drawn bodies, through the same cameras, detector errors and annotation.
library_fraction: 1.0
library: null  # null = the shipped library; or a directory from python -m pedstate.motion import
