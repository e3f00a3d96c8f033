"""The ``drift`` group: how fast a pedestrian moves across the image, less what the car's own
forward motion explains.

A crossing walker moves ~0.5-1 body lengths a second sideways; a stander does not, but from a
car driving forward every static point flows outward from the image centre at (u - centre) x
d log(scale) / dt. The residual (image velocity minus that flow, per body length) is what the
person adds; turning and pitch are not removed, so this is evidence, not a verdict. It needs no
legs: a walker whose two legs a pose estimator draws on one still drifts.

The body centre is the midpoint of the neck and the lower ankle, the segment whose length is the
``scale`` group's. Per frame, causal, (T, 6): x and y residual over the last 2, 8 and 30 frames
(per second, clipped to +-3), carried forward where the body is not seen; 0 before it is.
"""

from __future__ import annotations

from functools import partial

import numpy as np

from pedstate.features.scale import FPS, LAGS, LIMIT, LagStream, body_segment, lagged

DIM = 2 * len(LAGS)
HORIZON = 9 / 32  # image centre height / width (16:9 frames)


def image_centre(image_width: float) -> np.ndarray:
    """The point the car's forward flow spreads from: (W / 2, HORIZON x W)."""
    return np.array([0.5 * image_width, HORIZON * image_width])


def body_centre(kp: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """(N, 17, 3), (N, 17) -> (N, 3) [x, y, log length] of the neck-to-lower-ankle segment, NaN
    where the shoulders or both ankles are not seen."""
    neck, lower, length, ok = body_segment(kp, valid)
    s = np.column_stack([0.5 * (neck + lower), np.log(np.maximum(length, 1.0))])
    return np.where(ok[:, None], s, np.nan)


def _residual(now: np.ndarray, back: np.ndarray, span: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """(N, 3) signals now and ``span`` (N, 1) frames back -> (N, 2) residual image velocity per body
    length a second."""
    span = np.maximum(span, 1)
    v = (now[:, :2] - back[:, :2]) / span
    flow = (now[:, :2] - centre) * ((now[:, 2:3] - back[:, 2:3]) / span)
    r = np.clip((v - flow) / np.exp(now[:, 2:3]) * FPS, -LIMIT, LIMIT)
    return np.where(np.isfinite(r), r, 0.0).astype(np.float32)


def drift_features(kp: np.ndarray, valid: np.ndarray, image_width: float = 1920.0) -> np.ndarray:
    """(T, 17, 3) keypoints and (T, 17) validity of one track -> (T, 6) float32."""
    return lagged(body_centre(kp, valid), partial(_residual, centre=image_centre(image_width)), 2)


class DriftStream(LagStream):
    """``drift_features`` one frame at a time for slots of tracks."""

    def __init__(self, capacity: int = 0, image_width: float = 1920.0):
        super().__init__(body_centre, partial(_residual, centre=image_centre(image_width)), 3, 2, capacity)
