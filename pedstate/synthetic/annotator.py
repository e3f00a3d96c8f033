"""The annotated box: what a person drawing boxes frame by frame makes of the body's extent.

JAAD's boxes were drawn by hand in CVAT's interpolation mode (its XML says so): keyframes set by
eye and interpolated between, never fitted to the extremities every frame. Two effects of that
are modelled, both measured on JAAD's `high_visibility` train+val boxes with
``python -m pedstate.compare`` (never on test):

- Swinging limbs are followed only partly: each edge is the tight extent averaged over
  ``SMOOTH_FRAMES`` (5 frames, 1/6 s) around the frame. Without it, generated walkers' box width
  changed 1.4-1.6x as much per frame as JAAD's; with it, 1.0-1.2x.
- The box is placed a little off each frame, as a whole: a sideways shift, independent per frame,
  of 0.7 x (0.3 px + 0.17% of the box height) RMS. JAAD's standing pedestrians' box centres jerk
  (|second difference|) about twice as much as rounding to whole pixels explains, but their width
  does not change more than a generated stander's, so the error moves both edges together. Without
  it, generated standers' centre jerk was 0.5x JAAD's; with it, 1.0-1.15x.

Ego-motion and the pedestrians' own motion are simulated elsewhere (camera, behaviour); what
remains different is in docs/synthetic.md.
"""

from __future__ import annotations

import numpy as np

SMOOTH_FRAMES = 5
SHIFT_PX, SHIFT_PER_HEIGHT, SHIFT_SCALE = 0.3, 0.0017, 0.7


def running_mean(x: np.ndarray, k: int) -> np.ndarray:
    """Centred mean over k frames along axis 0, the ends padded with their edge values."""
    if k <= 1 or len(x) == 0:
        return x.copy()
    pad = np.pad(x, ((k // 2, k - 1 - k // 2), (0, 0)), mode="edge")
    c = np.cumsum(np.vstack([np.zeros((1, x.shape[1])), pad]), axis=0)
    return (c[k:] - c[:-k]) / k


def annotate(rng: np.random.Generator, extent: np.ndarray) -> np.ndarray:
    """Tight per-frame extent (T, 4) xyxy -> the annotated box (T, 4), before rounding.

    Example:
        >>> extent = np.array([[100.0, 0, 140 + 10 * (i % 2), 200] for i in range(9)])
        >>> box = annotate(np.random.default_rng(0), extent)
        >>> float(np.ptp(box[2:-2, 2] - box[2:-2, 0])) < 3  # a 10 px flicker of one edge mostly averages out
        True
    """
    box = running_mean(extent, SMOOTH_FRAMES)
    h = extent[:, 3] - extent[:, 1]
    shift = rng.standard_normal(len(box)) * SHIFT_SCALE * (SHIFT_PX + SHIFT_PER_HEIGHT * h)
    box[:, [0, 2]] += shift[:, None]
    return box
