"""The age group: 1 on a track's first frame only, and the frames since it over AGE, saturating."""

from __future__ import annotations

import numpy as np

from pedstate.features.groups import AGE, track_age


def test_first_frame_flag_and_saturation():
    a = track_age(AGE + 5)
    assert a.shape == (AGE + 5, 2) and a.dtype == np.float32
    np.testing.assert_array_equal(a[:, 0], np.arange(AGE + 5) == 0)
    np.testing.assert_allclose(a[:3, 1], np.array([0, 1, 2]) / AGE)
    np.testing.assert_array_equal(a[AGE:, 1], 1.0)  # young no more from AGE frames on
    # a stream's per-track counts give the same rows as the whole track's
    np.testing.assert_array_equal(track_age(3, np.array([AGE + 4, 0, 7])), a[[AGE + 4, 0, 7]])
