"""Ray-cast depth of the hand surface with a D435-like error model, and noisy landmarks."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import numpy as np

from hyperpalm_hand_model import HandShape
from hyperpalm_pose.geometry import F64
from hyperpalm_schemas.camera_model import Intrinsics

D435 = Intrinsics(fx=615.0, fy=615.0, cx=320.5, cy=240.5, width=640, height=480)
"""A D435 colour stream at 640x480 (depth aligned to it)."""


@dataclass(frozen=True)
class SensorModel:
    """Depth error and landmark error; defaults follow D435 and MediaPipe behaviour."""

    depth_noise_k: float = 0.004
    """Per-pixel depth sigma = k z² (stereo: error grows with distance squared)."""
    depth_corr_k: float = 0.002
    """Spatially correlated sigma = k z² (8-pixel blobs, like stereo matching windows)."""
    hole_rate: float = 0.02
    blob_hole_rate: float = 0.03
    flying_rate: float = 0.4
    edge_drop_rate: float = 0.3
    baseline_m: float = 0.05
    background_m: float = 1.4
    quant_m: float = 0.001
    landmark_sigma_px: float = 1.5
    landmark_bias_px: float = 1.0
    outlier_rate: float = 0.1
    outlier_px: tuple[float, float] = (8.0, 25.0)
    landmark_outlier_rate: float = 0.0
    """Each landmark, each frame, jumps by ``outlier_px`` with this chance (on top of the
    frame-level ``outlier_rate``)."""


def capsule_hits(d: F64, pa: F64, pb: F64, ra: float) -> F64:
    """Distance along unit rays d (N, 3) from the origin to a capsule; inf = miss."""
    ba = pb - pa
    oa = -pa
    baba = ba @ ba
    bard = d @ ba
    baoa = ba @ oa
    a = baba - bard**2
    b = baba * (d @ oa) - baoa * bard
    c = baba * (oa @ oa) - baoa**2 - ra**2 * baba
    h = b * b - a * c
    with np.errstate(invalid="ignore", divide="ignore"):
        t = (-b - np.sqrt(h)) / a
        y = baoa + t * bard
        out = np.where((h >= 0) & (y > 0) & (y < baba), t, np.inf)
        # Spherical caps at whichever end the body test fell off.
        for end, sel in ((pa, y <= 0), (pb, y >= baba)):
            bc = d @ -end
            hc = bc * bc - (end @ end - ra**2)
            tc = -bc - np.sqrt(hc)
            hit = (h >= 0) & sel & (hc > 0) & (tc > 0)
            out = np.where(hit, np.minimum(out, tc), out)
    return out


def ellipsoid_hits(d: F64, centre: F64, axes: F64, clip: F64, rot: F64) -> F64:
    """Ray distance to an ellipsoid (axes = columns of ``rot``) cut to |x|, |y| < clip."""
    dl = (d @ rot) / axes
    ol = (-centre @ rot) / axes
    a = np.sum(dl * dl, 1)
    b = dl @ ol
    c = ol @ ol - 1.0
    h = b * b - a * c
    with np.errstate(invalid="ignore"):
        t = (-b - np.sqrt(h)) / a
    local = (t[:, None] * dl + ol) * axes
    inside = (np.abs(local[:, 0]) < clip[0]) & (np.abs(local[:, 1]) < clip[1])
    return np.where((h >= 0) & (t > 0) & inside, t, np.inf)


def render_depth(
    shape: HandShape,
    rot: F64,
    pos: F64,
    k: Intrinsics,
    sensor: SensorModel,
    rng: np.random.Generator,
) -> np.ndarray:
    """Depth (H, W) float32 metres of the hand posed by (rot, pos) over a flat background."""
    caps = shape.capsules.copy()
    caps[:, 0:3] = caps[:, 0:3] @ rot.T + pos
    caps[:, 3:6] = caps[:, 3:6] @ rot.T + pos
    ends = np.vstack([caps[:, 0:3], caps[:, 3:6]])
    margin = 0.03 * k.fx / ends[:, 2].min()
    uv = k.project(ends)
    lo = np.floor(uv.min(0) - margin).astype(int).clip(0, [k.width - 1, k.height - 1])
    hi = np.ceil(uv.max(0) + margin).astype(int).clip(0, [k.width - 1, k.height - 1])
    uu, vv = np.meshgrid(np.arange(lo[0], hi[0] + 1), np.arange(lo[1], hi[1] + 1))
    rays = k.rays(np.column_stack([uu.ravel(), vv.ravel()]).astype(np.float64))
    d = (rays / np.linalg.norm(rays, axis=1, keepdims=True)).reshape(*uu.shape, 3)
    t = np.full(uu.shape, np.inf)

    def update(pts: F64, radius: float, hit: Callable[[F64], F64]) -> None:
        # Only the pixels this primitive can cover: its projected box plus its radius.
        p = k.project(pts)
        r = radius * k.fx / pts[:, 2].min() + 2
        a = np.floor(p.min(0) - r).astype(int) - lo
        b = np.ceil(p.max(0) + r).astype(int) - lo + 1
        a, b = np.maximum(a, 0), np.minimum(b, [uu.shape[1], uu.shape[0]])
        if (a < b).all():
            sub = d[a[1] : b[1], a[0] : b[0]]
            t[a[1] : b[1], a[0] : b[0]] = np.minimum(
                t[a[1] : b[1], a[0] : b[0]], hit(sub.reshape(-1, 3)).reshape(sub.shape[:2])
            )

    for c in caps:
        pa, pb, ra = c[0:3], c[3:6], float(c[6])
        update(np.vstack([pa, pb]), ra, partial(capsule_hits, pa=pa, pb=pb, ra=ra))
    signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T
    for e in shape.ellipsoids:
        centre = rot @ e[0:3] + pos
        corners = centre + (signs * [e[6], e[7], e[5]]) @ rot.T
        update(
            corners, 0.0, partial(ellipsoid_hits, centre=centre, axes=e[3:6], clip=e[6:8], rot=rot)
        )
    fg_box = np.where(np.isfinite(t), t * d[..., 2], 0.0)
    u0, v0 = lo
    u1, v1 = hi

    # The sensor errors are simulated on the hand's neighbourhood (the estimators never look
    # further); the far background stays flat, which keeps a frame at tens of milliseconds.
    pad = 48
    ru0, rv0 = max(u0 - pad, 0), max(v0 - pad, 0)
    ru1, rv1 = min(u1 + pad, k.width - 1), min(v1 + pad, k.height - 1)
    depth = np.full((rv1 - rv0 + 1, ru1 - ru0 + 1), sensor.background_m)
    fg = np.zeros(depth.shape, dtype=bool)
    box = (slice(v0 - rv0, v1 - rv0 + 1), slice(u0 - ru0, u1 - ru0 + 1))
    depth[box] = np.where(fg_box > 0, fg_box, sensor.background_m)
    fg[box] = fg_box > 0
    full = np.full((k.height, k.width), sensor.background_m, dtype=np.float32)
    full[rv0 : rv1 + 1, ru0 : ru1 + 1] = corrupt(depth, fg, k, sensor, rng)
    return full


def corrupt(
    depth: F64, fg: np.ndarray, k: Intrinsics, s: SensorModel, rng: np.random.Generator
) -> F64:
    """Add D435 errors: z² noise (white + blobby), holes, flying pixels, IR shadow."""
    h, w = depth.shape
    z2 = depth**2
    coarse = rng.standard_normal((h // 8 + 2, w // 8 + 2))
    corr = np.kron(coarse, np.ones((8, 8)))[:h, :w]
    out = depth + z2 * (s.depth_noise_k * rng.standard_normal((h, w)) + s.depth_corr_k * corr)
    # Depth edges: neighbours across a jump become a mix of both surfaces, or drop out.
    jump = np.zeros_like(fg)
    jump[:, 1:] |= fg[:, 1:] != fg[:, :-1]
    jump[:, :-1] |= fg[:, 1:] != fg[:, :-1]
    jump[1:, :] |= fg[1:, :] != fg[:-1, :]
    jump[:-1, :] |= fg[1:, :] != fg[:-1, :]
    r = rng.random((h, w))
    fly = jump & (r < s.flying_rate)
    near = np.where(fg, depth, np.nan)
    near_val = np.nanmedian(near) if fg.any() else s.background_m
    mix = rng.random((h, w))
    out[fly] = (mix * near_val + (1 - mix) * s.background_m)[fly]
    out[jump & (r >= s.flying_rate) & (r < s.flying_rate + s.edge_drop_rate)] = 0.0
    # The IR projector/emitter baseline leaves a shadow on the background beside the hand.
    if fg.any():
        width = int(s.baseline_m * k.fx * (1 / near_val - 1 / s.background_m))
        shadow = np.zeros_like(fg)
        for sh in range(1, max(width, 1) + 1):
            shadow[:, :-sh] |= fg[:, sh:]
        out[shadow & ~fg] = 0.0
    blobs = np.kron(rng.random((h // 6 + 1, w // 6 + 1)), np.ones((6, 6)))[:h, :w]
    out[(blobs < s.blob_hole_rate) | (rng.random((h, w)) < s.hole_rate)] = 0.0
    return np.where(out > 0, np.round(out / s.quant_m) * s.quant_m, 0.0)


class LandmarkNoise:
    """MediaPipe-like 2-D error: white jitter, a slowly drifting bias, and rare outliers."""

    def __init__(self, sensor: SensorModel, rng: np.random.Generator) -> None:
        self.s = sensor
        self.rng = rng
        self.bias = np.zeros((21, 2))

    def apply(self, uv: F64, scale_px: float = 1.0) -> F64:
        s, rng = self.s, self.rng
        self.bias = 0.9 * self.bias + np.sqrt(1 - 0.81) * s.landmark_bias_px * rng.standard_normal(
            (21, 2)
        )
        out = uv + scale_px * (self.bias + s.landmark_sigma_px * rng.standard_normal((21, 2)))
        if rng.random() < s.outlier_rate:
            i = rng.integers(21)
            ang = rng.uniform(0, 2 * np.pi)
            out[i] += rng.uniform(*s.outlier_px) * np.array([np.cos(ang), np.sin(ang)])
        if s.landmark_outlier_rate > 0:
            jump = rng.random(21) < s.landmark_outlier_rate
            angles = rng.uniform(0, 2 * np.pi, 21)
            sizes = rng.uniform(*s.outlier_px, 21)
            out[jump] += (sizes[:, None] * np.column_stack([np.cos(angles), np.sin(angles)]))[jump]
        return out
