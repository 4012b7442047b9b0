"""``np.linalg.solve``, ``eigh`` and ``svd`` for the small float64 matrices of the per-frame
fits, without ``np.linalg``'s per-call wrapper.

Each calls the same LAPACK gufunc ``np.linalg`` calls, so the results are the same bits; the
wrapper's type checks and ``errstate`` cost 6-8 µs a call, more than the 3x3 or 7x7 LAPACK call
itself. A result that is not finite (a LAPACK failure, or NaN in) is computed again by
``np.linalg``, which raises ``LinAlgError`` as before where LAPACK failed.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.linalg import _umath_linalg
from numpy.typing import NDArray

F64 = NDArray[np.float64]
# numpy < 2 splits the full SVD by shape; m >= n (taller than wide) is every use here.
_SVD_FULL = getattr(_umath_linalg, "svd_f", None) or _umath_linalg.svd_m_f  # type: ignore[attr-defined]


def solve(a: F64, b: F64) -> F64:
    """``np.linalg.solve(a, b)`` for a square ``a`` and a 1-D ``b``."""
    x: F64 = _umath_linalg.solve1(a, b, signature="dd->d")
    if not math.isfinite(float(x @ x)):
        return np.asarray(np.linalg.solve(a, b), dtype=np.float64)
    return x


def eigh(a: F64) -> tuple[F64, F64]:
    """``np.linalg.eigh(a)``: eigenvalues ascending, eigenvectors as columns."""
    w: F64
    v: F64
    w, v = _umath_linalg.eigh_lo(a, signature="d->dd")
    if not math.isfinite(float(w @ w)):
        w, v = np.linalg.eigh(a)
    return w, v


def svd(a: F64) -> tuple[F64, F64, F64]:
    """``np.linalg.svd(a)`` (full matrices) of an ``a`` at least as tall as wide: ``u``,
    singular values, ``vh``."""
    u: F64
    s: F64
    vh: F64
    u, s, vh = _SVD_FULL(a, signature="d->ddd")
    if not math.isfinite(float(s @ s)):
        u, s, vh = np.linalg.svd(a)
    return u, s, vh
