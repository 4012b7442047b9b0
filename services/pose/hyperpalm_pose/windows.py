"""Depth windows around pixels, which both depth estimators sample."""

from __future__ import annotations

import numpy as np

from hyperpalm_pose.geometry import F64


def window_offsets(half: int) -> tuple[np.ndarray, np.ndarray]:
    r = np.arange(-half, half + 1)
    du, dv = np.meshgrid(r, r)
    return du.ravel(), dv.ravel()


def sample_windows(
    depth: np.ndarray, uv: F64, half: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pixel columns, rows and depths of a (2 half + 1)² window around each pixel in ``uv``."""
    h, w = depth.shape
    du, dv = window_offsets(half)
    cu = np.rint(uv[:, 0]).astype(np.int64)
    cv = np.rint(uv[:, 1]).astype(np.int64)
    uu = np.clip(cu[:, None] + du[None, :], 0, w - 1)
    vv = np.clip(cv[:, None] + dv[None, :], 0, h - 1)
    return uu, vv, depth[vv, uu].astype(np.float64)
