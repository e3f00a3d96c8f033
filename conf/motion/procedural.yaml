# How the generated pedestrians move: motion=procedural (the default) | library | mixed.
# procedural: every pedestrian by the gait and standing models of pedstate.synthetic.
library_fraction: 0.0
# the motion library (python -m pedstate.motion import ...): null = the one the package ships
library: null
