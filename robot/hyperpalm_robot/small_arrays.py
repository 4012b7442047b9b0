"""numpy's clip and nan_to_num for the loop's 2- to 12-vectors, at a fraction of their cost.

At 100 Hz the wrappers cost more than the arithmetic: ``np.nan_to_num`` takes ~25 µs on a
3-vector and ``np.clip`` ~6 µs. Results are the same as those functions', NaN included.
"""

from __future__ import annotations

import numpy as np


def clip(a: np.ndarray, low: np.ndarray | float, high: np.ndarray | float) -> np.ndarray:
    """``np.clip(a, low, high)`` for float arrays."""
    return np.minimum(np.maximum(a, low), high)


def clip_scalar(x: float, low: float, high: float) -> float:
    """``float(np.clip(x, low, high))``; NaN stays NaN."""
    return min(max(x, low), high)


def finite_or_zero(a: np.ndarray) -> np.ndarray:
    """``np.nan_to_num(a, nan=0.0, posinf=0.0, neginf=0.0)``; ``a`` itself when all finite."""
    return a if np.isfinite(a).all() else np.nan_to_num(a, nan=0.0, posinf=0.0, neginf=0.0)


def nan_to_zero(a: np.ndarray) -> np.ndarray:
    """``np.nan_to_num(a, nan=0.0)`` (infinities become the largest floats); ``a`` itself
    when all finite."""
    return a if np.isfinite(a).all() else np.nan_to_num(a, nan=0.0)


def peak(a: np.ndarray) -> float:
    """``np.max(np.abs(a))``."""
    return float(np.abs(a).max())
