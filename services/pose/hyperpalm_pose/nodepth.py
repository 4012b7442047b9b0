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
    kabsch,
    palm_frame,
)
from hyperpalm_schemas.camera_model import Intrinsics

QUALITY_WORLD = 0.65
"""The best no-depth quality: above the drive threshold (0.5), below a good depth frame."""
QUALITY_TEMPLATE = 0.15
FIT_SCALE = 0.12
"""Reprojection error, as a share of the palm's length in pixels, that costs a factor e."""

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
    uv: F64, k: Intrinsics, world_m: F64 | None, method: str, palm_length_m: float = 0.0
) -> PoseResult | None:
    """A pose from pixels alone; None if the landmarks are unusable.

    With world landmarks: their shape at MediaPipe's own metric scale (or rescaled to an
    enrolled ``palm_length_m``, wrist to middle knuckle) gives the rotation (their axes are
    the camera's) and, through the projection equations, the translation; the quality says
    how well that shape explains the pixels, at most ``QUALITY_WORLD``. Without them a template
    palm is fitted to the five palm pixels (``QUALITY_TEMPLATE``: never enough to drive).
    """
    if not np.isfinite(uv).all():
        return None
    if world_m is not None and np.isfinite(world_m).all():
        world = np.asarray(world_m, dtype=np.float64)
        length = float(np.linalg.norm(world[MIDDLE_MCP] - world[WRIST]))
        if length < 1e-4:
            return None
        if palm_length_m > 0:
            world = world * (palm_length_m / length)
        t = solve_translation(world, uv, k)
        # MediaPipe's pixel jumps: re-solve without landmarks far off the projected shape.
        res = np.linalg.norm(k.project(world + t) - uv, axis=1)
        keep = res <= max(3.0 * float(np.median(res)), 3.0)
        if keep.sum() >= 8 and not keep.all():
            t = solve_translation(world[keep], uv[keep], k)
            res = np.linalg.norm(k.project(world + t) - uv, axis=1)
        centre, rotation = palm_frame(world)
        position = centre + t
        palm_px = float(np.linalg.norm(uv[MIDDLE_MCP] - uv[WRIST]))
        fit = float(np.median(res)) / max(palm_px, 1.0)
        # A shape that explains the pixels to a few per cent of the palm is a hand seen right;
        # MediaPipe's jumps or a wrong 3-D shape leave more.
        quality = QUALITY_WORLD * float(np.exp(-((fit / FIT_SCALE) ** 2)))
        details = {"no_depth": 1.0, "reprojection": fit}
        note = "no depth: pose from landmarks and hand size"
    else:
        template = TEMPLATE_PALM - TEMPLATE_PALM.mean(axis=0)
        r, t = pose_from_template(uv[list(PALM)], k, template)
        rotation, position, quality = r, t, QUALITY_TEMPLATE
        details = {"no_depth": 1.0}
        note = "no depth and no world landmarks: template palm"
    if position[2] <= 0.05 or not np.isfinite(position).all():
        return None
    return PoseResult(position, rotation, quality, False, method, details, note=note)
