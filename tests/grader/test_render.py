"""The renderer's read-back: NaN pixels come back quiet, whatever the driver left in an unwritten output."""

from __future__ import annotations

import numpy as np

from grader.render import _quiet


def test_a_signalling_nan_read_back_is_quiet_so_later_conversions_raise_nothing() -> None:
    pixels = np.array([0x7FA00000, 0x3F800000, 0x7FC00000], dtype=np.uint32).view(np.float32)  # sNaN, 1.0, qNaN
    with np.errstate(invalid="raise"):  # the signalling NaN itself raises here: pixels.astype(np.float64)
        converted = _quiet(pixels).astype(np.float64)
    assert np.isnan(converted[[0, 2]]).all() and converted[1] == 1.0
