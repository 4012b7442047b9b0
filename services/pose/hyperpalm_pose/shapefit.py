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

import math
from dataclasses import dataclass

import numpy as np

from hyperpalm_pose import lapack
from hyperpalm_pose.geometry import F64, kabsch, palm_frame, pixel_rays
from hyperpalm_pose.palm import median_rows, patch_depth
from hyperpalm_schemas.camera_model import Intrinsics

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
    wide_iterations: int = 2
    """The first iterations' Tukey width is three times ``tukey`` (the start may be ~10° off).
    Three iterations (one wide) were as accurate on the tuning runs (many_hands, 2 × 36
    trajectories) at 3/5 of the cost, but not on the held-out hands (2.43 → 2.61°, worst
    trajectory 3.87 → 5.49°): five stay."""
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
        w = w - w.sum(axis=0) / len(w)  # w.mean(axis=0), without its wrapper
        if self.shape is None:
            self.shape, self.count = w, 1
            return np.eye(3)
        q, _ = kabsch(w, self.shape)
        self.count += 1
        shape = self.shape + (w @ q.T - self.shape) / min(self.count, self.o.template_frames)
        self.shape = shape - shape.sum(axis=0) / len(shape)
        return q

    def fit(
        self,
        uv: F64,
        world_m: F64,
        depth: np.ndarray,
        k: Intrinsics,
        near_m: float,
        band_m: float,
        z: F64 | None = None,
    ) -> ShapeFit | None:
        """Update the shape with ``world_m``, then fit it to the pixels and the depth at them
        (a robust Gauss-Newton fit of rotation, translation and scale); None with too few
        landmarks on the hand or a fit that is not a hand's size. ``z``: the landmarks'
        ``patch_depth(depth, uv, 2, near_m, band_m)`` when the caller has it already."""
        to_shape = self.update(world_m)
        assert self.shape is not None
        if z is None:
            z = patch_depth(depth, uv, 2, near_m, band_m)
        if np.count_nonzero(z > 0) < self.o.min_landmarks:
            return None
        fitted = fit_pose(self.shape, uv, z, k, to_shape.T, self.o)
        if fitted is None:
            return None
        r, t, s, inliers = fitted
        if not 0.7 < s < 1.4 or inliers < self.o.min_landmarks:
            return None  # not a hand's size: the fit latched onto something else
        centre, axes = palm_frame(self.shape)
        return ShapeFit(s * r @ centre + t, r @ axes, s, inliers)


# The derivatives of a joint's camera coordinates X, Y, Z, and of its depth residual before its
# sd, by the seven parameters: rotation (left, d(exp(w) a)/dw = -[a]x), translation, log scale:
# dX = (0, a2, -a1, 1, 0, 0, a0), dY = (-a2, 0, a0, 0, 1, 0, a1), dZ = (a1, -a0, 0, 0, 0, 1, a2),
# d(depth) = dZ with a2 - s off for the scale (the skin offset scales too). As gathers from a
# row's (a0, a1, a2, 1, 0, a2 - s off), with signs.
_D_IDX = np.array(
    [[4, 2, 1, 3, 4, 4, 0], [2, 4, 0, 4, 3, 4, 1], [1, 0, 4, 4, 4, 3, 2], [1, 0, 4, 4, 4, 3, 5]]
)
_D_SIGN = np.ones((4, 7))
_D_SIGN[0, 2] = _D_SIGN[1, 0] = _D_SIGN[2, 1] = _D_SIGN[3, 1] = -1.0


def _derivative_map() -> F64:
    """The rows a joint adds to the Jacobian (before their weights): dX - pu dZ, dY - pv dZ
    and d(depth), as one product of the joint's (a0, a1, a2, 1, pu (a0, a1, a2, 1),
    pv (a0, a1, a2, 1), a2 - s off) with this (13, 21) matrix of 0 and ±1. Each entry sums at
    most two terms, so the product has the same bits as the terms taken one by one."""
    col = {0: 0, 1: 1, 2: 2, 3: 3, 5: 12}  # a gather index's column (4, the zero, has none)
    m = np.zeros((13, 3, 7))
    for j in range(7):
        for row in range(2):
            if _D_IDX[row, j] in col:
                m[col[_D_IDX[row, j]], row, j] += _D_SIGN[row, j]
            if _D_IDX[2, j] in col:  # - p dZ, from the row's p block (dZ never takes a2 - s off)
                m[4 + 4 * row + col[_D_IDX[2, j]], row, j] -= _D_SIGN[2, j]
        if _D_IDX[3, j] in col:
            m[col[_D_IDX[3, j]], 2, j] += _D_SIGN[3, j]
    return m.reshape(13, 21)


_D_MAP = _derivative_map()
_DAMP = 1e-6 * np.eye(7)


def fit_pose(
    shape: F64, uv: F64, z: F64, k: Intrinsics, r0: F64, o: ShapeFitOptions
) -> tuple[F64, F64, float, int] | None:
    """(R, t, s, depth inliers) with s R shape + t the joints: pixels and depth (0 = none) of
    the 21 landmarks, starting from rotation ``r0`` (the world landmarks' own).

    Residuals in units of their sd: the pixel (u, v) and the depth of the skin in front of
    the joint; Tukey weights, wide in the first ``o.wide_iterations`` (the start may be off)."""
    n = len(shape)
    ok = z > 0
    off = SURFACE_M
    rays = pixel_rays(k, uv)
    r, s = r0, 1.0
    a = shape @ r.T
    t = median_rows(rays[ok] * (z[ok] + off[ok])[:, None] - a[ok])
    f = np.array([k.fx, k.fy]) / o.pixel_sd_px
    px_off = (np.array([k.cx, k.cy]) - uv[:, :2]) / o.pixel_sd_px
    # The residuals are kept negated (-f p - px_off is -(f p + px_off) exactly), so the normal
    # equations' right side needs no negation.
    neg_f, neg_px_off = -f, -px_off
    sz = 1.0 / o.depth_sd_m
    okf = ok.astype(np.float64)
    ext = np.empty((n, 13))  # (a0, a1, a2, 1, pu (a0, a1, a2, 1), pv (a0, a1, a2, 1), a2 - s off)
    ext[:, 3] = 1.0
    ext_p = ext[:, 4:12].reshape(n, 2, 4)  # a view
    w3 = np.empty((n, 3, 1))  # each row's weight: fu / Z, fv / Z (by the pixel's), depth's
    jac = np.empty((n, 3, 7))
    res = np.empty((n, 3))  # minus the weighted residuals
    jm, rv = jac.reshape(3 * n, 7), res.reshape(3 * n)
    sq = np.empty((n, 2))  # each landmark's squared residuals: pixel (u² + v²), depth
    wz = okf
    # Tukey's width², wide for the first iterations
    widths = [
        (o.tukey if it >= o.wide_iterations else 3 * o.tukey) ** 2 for it in range(o.iterations)
    ]
    for c2 in widths:
        a = s * shape @ r.T
        x = a + t
        zc = x[:, 2]
        if np.minimum.reduce(zc) <= 0.05:
            return None
        iz = 1.0 / zc
        p = x[:, :2] * iz[:, None]  # (pu, pv)
        neg_ruv = neg_f * p + neg_px_off
        soff = s * off
        neg_rz = (z - (zc - soff)) * sz  # weighted by 0 where there is no depth
        ruv2 = neg_ruv * neg_ruv
        np.add(ruv2[:, 0], ruv2[:, 1], out=sq[:, 0])
        np.multiply(neg_rz, neg_rz, out=sq[:, 1])
        tukey = np.maximum(1 - sq / c2, 0.0)  # sqrt of Tukey's weight: pixel, depth
        wp = tukey[:, 0]
        wz = tukey[:, 1] * okf
        ext[:, :3] = a
        np.subtract(a[:, 2], soff, out=ext[:, 12])
        np.multiply(p[:, :, None], ext[:, None, :4], out=ext_p)
        # d(u)/d. = fu/Z (dX - pu dZ), d(v)/d. likewise, each weighted.
        wpc = wp[:, None]
        np.multiply(f * iz[:, None], wpc, out=w3[:, :2, 0])
        np.multiply(sz, wz, out=w3[:, 2, 0])
        np.multiply((ext @ _D_MAP).reshape(n, 3, 7), w3, out=jac)
        np.multiply(neg_ruv, wpc, out=res[:, :2])
        np.multiply(neg_rz, wz, out=res[:, 2])
        jt = jm.T
        step = lapack.solve(jt @ jm + _DAMP, jt @ rv)
        w0, w1, w2, *_, log_s = step.tolist()
        r = _rodrigues(w0, w1, w2) @ r
        t = t + step[3:6]
        s = s * math.exp(min(max(log_s, -0.3), 0.3))
    return r, t, s, int(np.count_nonzero(wz))


def _rodrigues(x: float, y: float, z: float) -> F64:
    """The rotation by rotation vector (x, y, z)."""
    th = math.sqrt(x * x + y * y + z * z)
    if th < 1e-12:
        return np.eye(3)
    kx, ky, kz = x / th, y / th, z / th
    sn, cs = math.sin(th), 1.0 - math.cos(th)
    # I + sin θ [k]x + (1 - cos θ) [k]x², written out.
    return np.array(
        [
            [1.0 - cs * (ky * ky + kz * kz), cs * kx * ky - sn * kz, cs * kx * kz + sn * ky],
            [cs * kx * ky + sn * kz, 1.0 - cs * (kx * kx + kz * kz), cs * ky * kz - sn * kx],
            [cs * kx * kz - sn * ky, cs * ky * kz + sn * kx, 1.0 - cs * (kx * kx + ky * ky)],
        ]
    )
