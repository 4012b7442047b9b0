"""The palm's per-row median equals numpy's nanmedian, NaN rows and even counts included."""

from __future__ import annotations

import warnings

import numpy as np

from hyperpalm_pose.palm import row_nanmedian


def test_row_nanmedian_is_nanmedian() -> None:
    rng = np.random.default_rng(0)
    for _ in range(2000):
        rows, cols = rng.integers(1, 30), rng.integers(1, 40)
        z = rng.integers(300, 2000, (rows, cols)) * rng.choice([1.0, 0.001, 1.7e-3])
        z[rng.random((rows, cols)) < rng.random()] = np.nan
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            want = np.nanmedian(z, axis=1)
        np.testing.assert_array_equal(row_nanmedian(z), want)
