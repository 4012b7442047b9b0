"""The hand's pose from its own shape: the track's hand shape (MediaPipe's world landmarks,
averaged over the track) fitted to the landmarks' pixels and the depth at them.

Used when the palm plane cannot be trusted (fingers or the thumb across the palm hide it, but
the landmarks in front still have depth), and to check the plane when it can be.

Why a track's shape and not this frame's world landmarks: their per-landmark noise (a few mm
in every frame) turns the palm frame of one frame's five palm landmarks by ~5°, while a fit of
all 21 landmarks and a palm frame taken from their running mean are steady. Their orientation
(MediaPipe's least certain output) is not used at all, only their shape: the rotation comes
from the pixels (in the image plane) and the depth (the tilt).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hyperpalm_pose.geometry import F64, kabsch, palm_frame
from hyperpalm_pose.palm import patch_depth
from hyperpalm_schemas.camera_model import Intrinsics
from hyperpalm_schemas.rotations import rotvec_to_matrix

SURFACE_M = np.array([12, 12, 9, 8, 7] + [11, 8, 8, 7] * 4, dtype=np.float64) / 1000
"""How far in front of each joint centre the camera sees skin (wrist, thumb, then each finger's
knuckle, two joints and tip): half a palm's thickness at the wrist and the knuckles, about a
finger's radius along the fingers."""


@dataclass(frozen=True)
class ShapeFitOptions:
    pixel_sd_px: float = 3.0
    """What a landmark's pixel may be off by (noise, drift, the shape's own error)."""
    depth_sd_m: float = 0.004
    """What the depth at a landmark may be off by (sensor noise, skin vs joint)."""
    tukey: float = 3.0
    """Residuals beyond this many sd count for nothing (jumps, occluded landmarks)."""
    iterations: int = 5
    template_frames: int = 5
    """The track's shape is a running mean over about this many frames: a longer one lags
    the flexing fingers, and a fit to a lagging shape turns with them (15 frames: 2.5° RMSD
    on the tuning runs, 5: 2.1°, 3: 2.15°)."""
    min_landmarks: int = 8
    """Landmarks with depth (and agreeing pixels) needed for a fit."""


@dataclass(frozen=True)
class ShapeFit:
    position: F64
    """Palm centre (mean of wrist and four knuckles), camera frame, m."""
    rotation: F64
    """Hand axes as columns (as ``palm_frame``)."""
    scale: float
    """True size over the world landmarks' size."""
    inliers: int
    """Landmarks whose depth agrees with the fit."""


class ShapeTracker:
    """The track's hand shape, learned from the world landmarks frame by frame, and its fit."""

    def __init__(self, options: ShapeFitOptions | None = None) -> None:
        self.o = options or ShapeFitOptions()
        self.reset()

    def reset(self) -> None:
        self.shape: F64 | None = None
        self.count = 0

    def update(self, world_m: F64) -> F64:
        """Add this frame's world landmarks to the track's shape; returns the world-to-shape
        rotation (the shape keeps the first frame's orientation)."""
        w = np.asarray(world_m, dtype=np.float64)
        w = w - w.mean(axis=0)
        if self.shape is None:
            self.shape, self.count = w, 1
            return np.eye(3)
        q, _ = kabsch(w, self.shape)
        self.count += 1
        shape = self.shape + (w @ q.T - self.shape) / min(self.count, self.o.template_frames)
        self.shape = shape - shape.mean(axis=0)
        return q

    def fit(
        self,
        uv: F64,
        world_m: F64,
        depth: np.ndarray,
        k: Intrinsics,
        near_m: float,
        band_m: float,
    ) -> ShapeFit | None:
        """Update the shape with ``world_m``, then fit it to the pixels and the depth at them
        (a robust Gauss-Newton fit of rotation, translation and scale); None with too few
        landmarks on the hand or a fit that is not a hand's size."""
        to_shape = self.update(world_m)
        assert self.shape is not None
        z = patch_depth(depth, uv, 2, near_m, band_m)
        ok = z > 0
        if ok.sum() < self.o.min_landmarks:
            return None
        fitted = fit_pose(self.shape, uv, z, k, to_shape.T, self.o)
        if fitted is None:
            return None
        r, t, s, inliers = fitted
        if not 0.7 < s < 1.4 or inliers < self.o.min_landmarks:
            return None  # not a hand's size: the fit latched onto something else
        centre, axes = palm_frame(self.shape)
        return ShapeFit(s * r @ centre + t, r @ axes, s, inliers)


def fit_pose(
    shape: F64, uv: F64, z: F64, k: Intrinsics, r0: F64, o: ShapeFitOptions
) -> tuple[F64, F64, float, int] | None:
    """(R, t, s, depth inliers) with s R shape + t the joints: pixels and depth (0 = none) of
    the 21 landmarks, starting from rotation ``r0`` (the world landmarks' own)."""
    ok = z > 0
    off = SURFACE_M
    rays = k.rays(uv)
    r, s = r0, 1.0
    a = shape @ r.T
    t = np.median(rays[ok] * (z[ok] + off[ok])[:, None] - a[ok], axis=0)
    wz = ok.astype(np.float64)
    for it in range(o.iterations):
        a = s * shape @ r.T
        x = a + t
        zc = x[:, 2]
        if (zc <= 0.05).any():
            return None
        ru = (k.fx * x[:, 0] / zc + k.cx - uv[:, 0]) / o.pixel_sd_px
        rv = (k.fy * x[:, 1] / zc + k.cy - uv[:, 1]) / o.pixel_sd_px
        rz = np.where(ok, (zc - s * off - z) / o.depth_sd_m, 0.0)
        c = o.tukey if it >= 2 else 3 * o.tukey  # wide first: the start may be ~10° off
        wp = np.clip(1 - (np.hypot(ru, rv) / c) ** 2, 0, None)
        wz = np.where(ok, np.clip(1 - (rz / c) ** 2, 0, None), 0.0)
        # Jacobians in [rotation (left, 3), translation (3), log scale]: d(exp(w) a)/dw = -[a]x
        zero = np.zeros(len(a))
        dx = np.stack([zero, a[:, 2], -a[:, 1], np.ones_like(zero), zero, zero, a[:, 0]], 1)
        dy = np.stack([-a[:, 2], zero, a[:, 0], zero, np.ones_like(zero), zero, a[:, 1]], 1)
        dz = np.stack([a[:, 1], -a[:, 0], zero, zero, zero, np.ones_like(zero), a[:, 2]], 1)
        du = k.fx * (dx / zc[:, None] - (x[:, 0] / zc**2)[:, None] * dz) / o.pixel_sd_px
        dv = k.fy * (dy / zc[:, None] - (x[:, 1] / zc**2)[:, None] * dz) / o.pixel_sd_px
        dd = dz.copy()
        dd[:, 6] -= s * off
        dd /= o.depth_sd_m
        jac = np.concatenate([du * wp[:, None], dv * wp[:, None], dd * wz[:, None]])
        res = np.concatenate([ru * wp, rv * wp, rz * wz])
        # wp, wz are Tukey weights squared-rooted: (1 - e²)² as a weight on r²
        h = jac.T @ jac + 1e-6 * np.eye(7)
        step = np.linalg.solve(h, -jac.T @ res)
        r = rotvec_to_matrix(step[:3]) @ r
        t = t + step[3:6]
        s = s * float(np.exp(np.clip(step[6], -0.3, 0.3)))
    return r, t, s, int((wz > 0).sum())
