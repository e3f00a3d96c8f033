"""The clip viewer: ``python -m pedstate.view``, a clip's skeletons coloured by their predicted
state over the video or a blank canvas, with a timeline of p_walking per track.

Modules: ``track`` (what is drawn), ``render`` (drawing, numpy and Pillow), ``video`` (video in and
out: the ``view`` extra), ``clip`` (a clip to a video and a contact sheet), ``worst`` (evaluate's ``worst_clips``);
the command is ``__main__``.
"""
