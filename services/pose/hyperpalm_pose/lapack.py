"""``np.linalg.solve``, ``eigh`` and ``svd`` for the small float64 matrices of the per-frame
fits, without ``np.linalg``'s per-call wrapper.

Each calls the same LAPACK gufunc ``np.linalg`` calls, so the results are the same bits; the
wrapper's type checks and ``errstate`` cost 6-8 µs a call, more than the 3x3 or 7x7 LAPACK call
itself. A result that is not finite (a LAPACK failure, or NaN in) is computed again by
``np.linalg``, which raises ``LinAlgError`` as before where LAPACK failed.

The gufuncs are numpy's private ``numpy.linalg._umath_linalg``: a numpy without them (another
major version) makes ``FAST`` false and every call goes through ``np.linalg``, the same
results at the wrapper's cost.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

F64 = NDArray[np.float64]

_gufuncs: Any
try:
    from numpy.linalg import _umath_linalg as _gufuncs

    # numpy < 2 splits the full SVD by shape; m >= n (taller than wide) is every use here.
    _SVD_FULL = getattr(_gufuncs, "svd_f", None) or _gufuncs.svd_m_f
    _SOLVE1, _EIGH = _gufuncs.solve1, _gufuncs.eigh_lo
    FAST = True
except (ImportError, AttributeError):  # pragma: no cover - another numpy
    FAST = False


def solve(a: F64, b: F64) -> F64:
    """``np.linalg.solve(a, b)`` for a square ``a`` and a 1-D ``b``."""
    if not FAST:
        return np.asarray(np.linalg.solve(a, b), dtype=np.float64)
    x: F64 = _SOLVE1(a, b, signature="dd->d")
    if not math.isfinite(float(x @ x)):
        return np.asarray(np.linalg.solve(a, b), dtype=np.float64)
    return x


def eigh(a: F64) -> tuple[F64, F64]:
    """``np.linalg.eigh(a)``: eigenvalues ascending, eigenvectors as columns."""
    w: F64
    v: F64
    if not FAST:
        w, v = np.linalg.eigh(a)
        return w, v
    w, v = _EIGH(a, signature="d->dd")
    if not math.isfinite(float(w @ w)):
        w, v = np.linalg.eigh(a)
    return w, v


def svd(a: F64) -> tuple[F64, F64, F64]:
    """``np.linalg.svd(a)`` (full matrices) of an ``a`` at least as tall as wide: ``u``,
    singular values, ``vh``."""
    u: F64
    s: F64
    vh: F64
    if not FAST:
        u, s, vh = np.linalg.svd(a)
        return u, s, vh
    u, s, vh = _SVD_FULL(a, signature="d->ddd")
    if not math.isfinite(float(s @ s)):
        u, s, vh = np.linalg.svd(a)
    return u, s, vh
