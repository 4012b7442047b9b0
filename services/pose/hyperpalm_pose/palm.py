"""Depth samples of the palm: robust per-landmark depth and points inside the palm outline."""

from __future__ import annotations

import numpy as np

from hyperpalm_pose.geometry import F64
from hyperpalm_schemas.camera_model import Intrinsics

PALM_OUTLINE = (0, 5, 9, 13, 17)
"""Wrist, index, middle, ring and pinky knuckles: the palm polygon without the thumb's bulge."""


def patch_depth(depth: np.ndarray, uv: F64, half: int, near_m: float | None, band_m: float) -> F64:
    """Median valid depth in a patch around each pixel; 0 where nothing valid is near the hand."""
    h, w = depth.shape
    r = np.arange(-half, half + 1)
    du, dv = np.meshgrid(r, r)
    uu = np.clip(np.rint(uv[:, 0]).astype(int)[:, None] + du.ravel(), 0, w - 1)
    vv = np.clip(np.rint(uv[:, 1]).astype(int)[:, None] + dv.ravel(), 0, h - 1)
    z = depth[vv, uu].astype(np.float64)
    z[z <= 0] = np.nan
    if near_m is not None:
        # Background rejection: only depths near the hand's own depth count.
        z[np.abs(z - near_m) > band_m] = np.nan
    med = row_nanmedian(z)
    return np.where(np.isfinite(med), med, 0.0)


def row_nanmedian(z: F64) -> F64:
    """``np.nanmedian(z, axis=1)`` (NaN for a row with no number), at a tenth of its cost:
    for small arrays numpy takes a masked-array path that cost ~0.25 ms a call."""
    s = np.sort(z, axis=1)  # NaN sorts last
    n = np.count_nonzero(~np.isnan(z), axis=1)
    rows = np.arange(len(z))
    low = s[rows, np.maximum((n - 1) // 2, 0)]
    high = s[rows, np.minimum(n // 2, z.shape[1] - 1)]
    med = np.where(n % 2 == 1, low, (low + high) / 2)
    med[n == 0] = np.nan
    return med


def fan_pattern(rows: int) -> F64:
    """Barycentric (u, v) on a triangular grid: uniform samples of a triangle, shape (N, 2)."""
    uv = [(i / rows, j / rows) for i in range(rows + 1) for j in range(rows + 1 - i)]
    return np.array(uv, dtype=np.float64)


FAN = fan_pattern(12)


def finger_segments(uv: F64) -> tuple[F64, F64]:
    """2-D segments (starts, ends) of the fingers beyond the middle of their first phalanx and
    of the thumb beyond its MCP: what can lie in front of the palm when a finger curls."""
    starts, ends = [], []
    for base in (5, 9, 13, 17):
        chain = [0.5 * (uv[base] + uv[base + 1]), uv[base + 1], uv[base + 2], uv[base + 3]]
        starts += chain[:-1]
        ends += chain[1:]
    starts += [uv[2], uv[3]]
    ends += [uv[3], uv[4]]
    return np.array(starts), np.array(ends)


def far_from_fingers(px: F64, uv: F64, radius_px: float) -> np.ndarray:
    """True for pixels farther than ``radius_px`` from every finger segment (image plane)."""
    a, b = finger_segments(uv)
    ab = b - a
    t = np.einsum("nsk,sk->ns", px[:, None, :] - a[None], ab) / np.maximum(
        np.einsum("sk,sk->s", ab, ab), 1e-9
    )
    closest = a[None] + np.clip(t, 0.0, 1.0)[..., None] * ab[None]
    d2 = np.sum((px[:, None, :] - closest) ** 2, axis=-1)
    return np.asarray(d2.min(axis=1) > radius_px**2)


def palm_samples(
    depth: np.ndarray, uv: F64, k: Intrinsics, shrink: float, finger_m: float = 0.0
) -> tuple[F64, float, float]:
    """3-D points of valid depth inside the shrunken palm polygon; (points, valid fraction,
    fraction of the polygon no finger covers).

    The polygon is split into a fan of triangles around its centroid, each sampled on a fixed
    barycentric grid: no per-pixel inside test, a constant number of samples at any distance.
    With ``finger_m`` > 0, samples within that distance (at the palm's depth) of a finger or
    thumb in the image are left out: a curled finger in front of the palm is not palm.
    """
    poly = uv[list(PALM_OUTLINE)]
    c = poly.mean(axis=0)
    a = shrink * (poly - c)
    b = np.roll(a, -1, axis=0)
    # (N samples, M triangles, 2): c + u a_m + v b_m
    px = c + FAN[:, None, 0:1] * a[None] + FAN[:, None, 1:2] * b[None]
    px = px.reshape(-1, 2)
    ui = np.rint(px[:, 0]).astype(np.int64)
    vi = np.rint(px[:, 1]).astype(np.int64)
    inside = (ui >= 0) & (ui < depth.shape[1]) & (vi >= 0) & (vi < depth.shape[0])
    if not inside.any():
        return np.zeros((0, 3)), 0.0, 0.0
    ui, vi = ui[inside], vi[inside]
    z = depth[vi, ui].astype(np.float64)
    ok = z > 0
    considered = len(px)
    visible = 1.0
    if finger_m > 0 and ok.any():
        radius = finger_m * k.fx / float(np.median(z[ok]))
        free = far_from_fingers(np.column_stack([ui, vi]).astype(np.float64), uv, radius)
        visible = float(free.sum() / len(px))
        if free.sum() >= 24:  # else the palm is all but hidden: keep what there is
            ok &= free
            considered -= int((~free).sum())
    pts = k.deproject(ui[ok].astype(np.float64), vi[ok].astype(np.float64), z[ok])
    return pts, float(ok.sum() / max(considered, 1)), visible


def knuckle_gap(
    depth: np.ndarray, uv: F64, rays: F64, c: F64, n: F64, near_m: float, band_m: float
) -> float:
    """Median distance (m, along z) between the depth at these palm landmarks and the skin
    plane (point ``c``, normal ``n``) on their rays; 0 when none has depth. A plane fitted to
    something else than the palm (a thumb or fingers across it) misses the knuckles."""
    z = patch_depth(depth, uv, 2, near_m, band_m)
    ok = z > 0
    if not ok.any():
        return 0.0
    on_plane = (np.dot(c, n) / (rays[ok] @ n)) * rays[ok][:, 2]
    return float(np.median(np.abs(z[ok] - on_plane)))
