"""The hand's pose from its own shape: MediaPipe's world landmarks fitted to the depth at the
landmarks (a robust similarity fit). Used when the palm plane cannot be trusted: fingers or the
thumb across the palm hide it, but the landmarks in front still have depth."""

from __future__ import annotations

import numpy as np

from hyperpalm_pose.geometry import F64, palm_frame
from hyperpalm_pose.palm import patch_depth
from hyperpalm_schemas.camera_model import Intrinsics

SURFACE_M = 0.009
"""The camera sees skin about a finger's radius in front of a joint centre."""


def umeyama(src: F64, dst: F64) -> tuple[float, F64, F64]:
    """Scale s, rotation R, translation t minimising |s R src + t - dst|²."""
    cs, cd = src.mean(axis=0), dst.mean(axis=0)
    a, b = src - cs, dst - cd
    u, d, vt = np.linalg.svd(b.T @ a / len(src))
    sign = np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))])
    r = u @ sign @ vt
    var = float(np.mean(np.sum(a * a, axis=1)))
    s = float(np.trace(np.diag(d) @ sign) / max(var, 1e-12))
    return s, r, cd - s * r @ cs


def fit_shape(
    uv: F64, world_m: F64, depth: np.ndarray, k: Intrinsics, near_m: float, band_m: float
) -> tuple[F64, F64, float] | None:
    """(palm centre, hand axes, rms residual m) of the world landmarks fitted to the landmarks'
    depth, or None with fewer than eight landmarks on the hand."""
    z = patch_depth(depth, uv, 2, near_m, band_m)
    ok = z > 0
    if ok.sum() < 8:
        return None
    dst_all = k.rays(uv) * (z + SURFACE_M)[:, None]
    world = np.asarray(world_m, dtype=np.float64)
    keep = ok.copy()
    for _ in range(3):
        s, r, t = umeyama(world[keep], dst_all[keep])
        res = np.linalg.norm((s * world @ r.T + t) - dst_all, axis=1)
        limit = max(2.5 * float(np.median(res[keep])), 0.008)
        new = ok & (res < limit)
        if new.sum() < 8 or (new == keep).all():
            break
        keep = new
    if not 0.7 < s < 1.4:  # not a hand's size: the fit latched onto something else
        return None
    centre, axes = palm_frame(world)
    rms = float(np.sqrt(np.mean(res[keep] ** 2)))
    return s * r @ centre + t, r @ axes, rms
