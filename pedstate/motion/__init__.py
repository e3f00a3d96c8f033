"""Real human motion for training: BVH files read through joint maps, labelled by stated rules
(``labels``), kept compactly as a library of COCO-17 3D joints (``library``; the package ships one).
The generator (``pedstate.synthetic.filmed``) films it beside its procedural walkers."""

from pedstate.motion.library import LIBRARY_DIR, Library, Recording

__all__ = ["LIBRARY_DIR", "Library", "Recording"]
