"""The no-depth fallback: shape from world landmarks (or a template palm) plus a size prior."""

from __future__ import annotations

import numpy as np

from hyperpalm_pose.estimator import PoseResult
from hyperpalm_pose.geometry import (
    F64,
    MIDDLE_MCP,
    PALM,
    R_REF,
    WRIST,
    frame_from_axes,
    kabsch,
    palm_normal_sign,
)
from hyperpalm_schemas.camera_model import Intrinsics

PALM_LENGTH_M = 0.09
"""Hand-size prior: wrist to middle knuckle of an average adult hand."""

QUALITY_WORLD = 0.3
QUALITY_TEMPLATE = 0.15

# Template right palm in hand axes (x thumb side, y fingers, z palm normal), metres, wrist+MCPs.
TEMPLATE_PALM: F64 = np.array(
    [[0.0, -0.045, 0.0], [0.028, 0.040, 0.0], [0.007, 0.045, 0.0], [-0.013, 0.041, 0.0],
     [-0.031, 0.033, 0.0]]
)  # fmt: skip


def solve_translation(points: F64, uv: F64, k: Intrinsics) -> F64:
    """t such that points + t project onto uv: linear least squares in t."""
    xn = (uv[:, 0] - k.cx) / k.fx
    yn = (uv[:, 1] - k.cy) / k.fy
    n = len(points)
    a = np.zeros((2 * n, 3))
    b = np.zeros(2 * n)
    a[:n, 0], a[:n, 2], b[:n] = 1.0, -xn, xn * points[:, 2] - points[:, 0]
    a[n:, 1], a[n:, 2], b[n:] = 1.0, -yn, yn * points[:, 2] - points[:, 1]
    t, *_ = np.linalg.lstsq(a, b, rcond=None)
    return np.asarray(t, dtype=np.float64)


def pose_from_template(uv_palm: F64, k: Intrinsics, template: F64) -> tuple[F64, F64]:
    """Planar PnP by orthogonal iteration (Lu et al.), starting palm-facing-camera."""
    rays = k.rays(uv_palm)
    rays = rays / np.linalg.norm(rays, axis=1, keepdims=True)
    r = R_REF.copy()
    t = solve_translation(template @ r.T, uv_palm, k)
    for _ in range(12):
        cam = template @ r.T + t
        # Move each model point onto its line of sight, then refit the rigid motion.
        target = rays * np.sum(rays * cam, axis=1, keepdims=True)
        r, t = kabsch(template, target)
    return r, t


def estimate_without_depth(
    uv: F64, k: Intrinsics, world_m: F64 | None, method: str
) -> PoseResult | None:
    """A low-quality pose from pixels alone; None if the landmarks are unusable."""
    if not np.isfinite(uv).all():
        return None
    if world_m is not None and np.isfinite(world_m).all():
        world = np.asarray(world_m, dtype=np.float64)
        length = np.linalg.norm(world[MIDDLE_MCP] - world[WRIST])
        if length < 1e-4:
            return None
        world = world * (PALM_LENGTH_M / length)
        # MediaPipe world axes are camera-aligned, so only the translation is unknown.
        t = solve_translation(world, uv, k)
        palm = world[list(PALM)]
        rotation = frame_from_axes(palm[2] - palm[0], palm_normal_sign(world))
        position = palm.mean(axis=0) + t
        quality = QUALITY_WORLD
    else:
        template = TEMPLATE_PALM - TEMPLATE_PALM.mean(axis=0)
        r, t = pose_from_template(uv[list(PALM)], k, template)
        rotation, position, quality = r, t, QUALITY_TEMPLATE
    if position[2] <= 0.05 or not np.isfinite(position).all():
        return None
    return PoseResult(position, rotation, quality, False, method, {"no_depth": 1.0})
