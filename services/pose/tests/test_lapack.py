"""The direct LAPACK calls give np.linalg's results, bit for bit, and its errors."""

from __future__ import annotations

import numpy as np
import pytest

from hyperpalm_pose import lapack


def test_solve_eigh_and_svd_match_numpy_bit_for_bit() -> None:
    assert lapack.FAST, "this numpy has the gufuncs: the fast path is the one under test"
    rng = np.random.default_rng(3)
    for n in (3, 7):
        a = rng.normal(size=(n, n))
        b = rng.normal(size=n)
        assert np.array_equal(lapack.solve(a, b), np.linalg.solve(a, b))
        sym = a @ a.T
        for got, want in zip(lapack.eigh(sym), np.linalg.eigh(sym), strict=True):
            assert np.array_equal(got, want)
    tall = rng.normal(size=(21, 3))
    for got, want in zip(lapack.svd(tall), np.linalg.svd(tall), strict=True):
        assert np.array_equal(got, want)


def test_a_singular_system_raises_as_numpy_does() -> None:
    with pytest.raises(np.linalg.LinAlgError):
        lapack.solve(np.zeros((3, 3)), np.ones(3))


def test_without_the_gufuncs_every_call_goes_through_numpy(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(lapack, "FAST", False)
    a = np.array([[2.0, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 4.0]])
    assert np.array_equal(lapack.solve(a, np.ones(3)), np.linalg.solve(a, np.ones(3)))
    assert np.array_equal(lapack.eigh(a)[0], np.array([2.0, 3.0, 4.0]))
    assert np.array_equal(lapack.svd(a)[1], np.array([4.0, 3.0, 2.0]))
