"""Depth samples of the palm: robust per-landmark depth and points inside the palm outline."""

from __future__ import annotations

from functools import cache

import numpy as np

from hyperpalm_pose.geometry import F64, deproject
from hyperpalm_schemas.camera_model import Intrinsics

PALM_OUTLINE = (0, 5, 9, 13, 17)
"""Wrist, index, middle, ring and pinky knuckles: the palm polygon without the thumb's bulge."""
_OUTLINE = np.array(PALM_OUTLINE)
_NEXT = np.roll(np.arange(len(PALM_OUTLINE)), -1)


def patch_depth(depth: np.ndarray, uv: F64, half: int, near_m: float | None, band_m: float) -> F64:
    """Median valid depth in a patch around each pixel; 0 where nothing valid is near the hand."""
    h, w = depth.shape
    # (N, 2, patch): each pixel's patch columns and rows, clipped to the image; np.minimum
    # (np.maximum()) is np.clip at a third of its call cost.
    uv_patch = np.rint(uv[:, :2]).astype(np.intp)[:, :, None] + _patch_offsets(half)
    uv_patch = np.minimum(np.maximum(uv_patch, 0, out=uv_patch), ((w - 1,), (h - 1,)))
    z = depth[uv_patch[:, 1], uv_patch[:, 0]].astype(np.float64)
    bad = z <= 0
    if near_m is not None:
        # Background rejection: only depths near the hand's own depth count.
        bad |= np.abs(z - near_m) > band_m
    z[bad] = np.nan
    med = row_nanmedian(z)
    return np.where(np.isfinite(med), med, 0.0)


@cache
def _patch_offsets(half: int) -> np.ndarray:
    """Column and row offsets of a (2 half + 1)² patch, row-major, shape (2, patch)."""
    r = np.arange(-half, half + 1)
    du, dv = np.meshgrid(r, r)
    return np.array([du.ravel(), dv.ravel()])


def median(x: F64) -> float:
    """``np.median`` of a 1-D array without NaN (``median_rows``)."""
    return float(median_rows(x))


def median_rows(x: F64) -> F64:
    """``np.median(x, axis=0)`` (no NaN), without its generic-axis overhead (and
    ``np.partition``'s wrapper: the copy and the in-place partition it makes)."""
    m = len(x)
    h = m // 2
    part = x.copy()
    if m % 2:
        part.partition(h, axis=0)
        return np.asarray(part[h])
    part.partition((h - 1, h), axis=0)
    return np.asarray((part[h - 1] + part[h]) / 2)


def row_nanmedian(z: F64) -> F64:
    """``np.nanmedian(z, axis=1)`` (NaN for a row with no number), at a tenth of its cost:
    for small arrays numpy takes a masked-array path that cost ~0.25 ms a call."""
    s = np.sort(z, axis=1)  # NaN sorts last
    n = z.shape[1] - np.isnan(z).sum(axis=1)
    rows = np.arange(len(z))
    low = s[rows, np.maximum((n - 1) // 2, 0)]
    high = s[rows, np.minimum(n // 2, z.shape[1] - 1)]
    # An odd count has low == high, and (x + x) / 2 is x exactly; a row with no number has
    # NaN at both.
    return np.asarray((low + high) / 2)


def fan_pattern(rows: int) -> F64:
    """Barycentric (u, v) on a triangular grid: uniform samples of a triangle, shape (N, 2)."""
    uv = [(i / rows, j / rows) for i in range(rows + 1) for j in range(rows + 1 - i)]
    return np.array(uv, dtype=np.float64)


FAN = fan_pattern(12)


_BASES = np.array([5, 9, 13, 17])
# Segment ends as rows of the landmarks extended by the middles of the fingers' first
# phalanges (rows 21-24): per finger mid → PIP → DIP → tip, then the thumb's MCP → IP → tip.
_MIDS = 21 + np.arange(4)
_SEG_START = np.concatenate(
    [np.column_stack([_MIDS, _BASES + 1, _BASES + 2]).ravel(), np.array([2, 3])]
)
_SEG_END = np.concatenate(
    [np.column_stack([_BASES + 1, _BASES + 2, _BASES + 3]).ravel(), np.array([3, 4])]
)


def _segment_map() -> F64:
    """(28, 21): the segments' starts then ends as rows of the landmarks, 1 or two halves a row
    (exact: the same bits as ``ext`` gathered in ``finger_segments``)."""
    ext = np.zeros((25, 21))
    ext[np.arange(21), np.arange(21)] = 1.0
    ext[_MIDS, _BASES] = ext[_MIDS, _BASES + 1] = 0.5
    return np.concatenate([ext[_SEG_START], ext[_SEG_END]])


_SEG_MAP = _segment_map()


def finger_segments(uv: F64) -> tuple[F64, F64]:
    """2-D segments (starts, ends) of the fingers beyond the middle of their first phalanx and
    of the thumb beyond its MCP: what can lie in front of the palm when a finger curls."""
    ends = _SEG_MAP @ uv[:, :2]
    return ends[: len(_SEG_START)], ends[len(_SEG_START) :]


def far_from_fingers(px: F64, uv: F64, radius_px: float) -> np.ndarray:
    """True for pixels farther than ``radius_px`` from every finger segment (image plane)."""
    a, b = finger_segments(uv)
    ab = b - a
    inv = 1.0 / np.maximum(np.sum(ab * ab, axis=1), 1e-9)
    # (segments, pixels), pixels along the fast axis (a short fast axis costs numpy 3-5x):
    # offsets from each segment's start, then from the clamped projection on it.
    ax, ay, abx, aby = a[:, 0:1], a[:, 1:2], ab[:, 0:1], ab[:, 1:2]
    dx = px[:, 0] - ax
    dy = px[:, 1] - ay
    t = (dx * abx + dy * aby) * inv[:, None]
    np.clip(t, 0.0, 1.0, out=t)
    dx -= t * abx
    dy -= t * aby
    d2 = dx * dx
    d2 += dy * dy
    return np.asarray(d2.min(axis=0) > radius_px**2)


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
    poly = uv[_OUTLINE, :2]
    c = poly.sum(axis=0) / len(poly)
    a = shrink * (poly - c)
    b = a[_NEXT]
    # (N samples, M triangles, 2): c + u a_m + v b_m
    px = c + FAN[:, None, 0:1] * a[None] + FAN[:, None, 1:2] * b[None]
    pix = np.rint(px.reshape(-1, 2))
    considered = len(pix)
    h, w = depth.shape
    # The samples lie in the hull of the triangles' corners: all inside when its box is, with
    # a pixel to spare for the rounding (else test each).
    lo = c + np.minimum(a.min(axis=0), 0.0)
    hi = c + np.maximum(a.max(axis=0), 0.0)
    if not (lo[0] >= 0 and lo[1] >= 0 and hi[0] <= w - 1 and hi[1] <= h - 1):
        inside = (pix[:, 0] >= 0) & (pix[:, 0] < w) & (pix[:, 1] >= 0) & (pix[:, 1] < h)
        if not inside.any():
            return np.zeros((0, 3)), 0.0, 0.0
        pix = pix[inside]
    ui, vi = pix[:, 0].astype(np.intp), pix[:, 1].astype(np.intp)
    z = depth[vi, ui].astype(np.float64)
    ok = z > 0
    visible = 1.0
    if finger_m > 0 and ok.any():
        radius = finger_m * k.fx / median(z[ok])
        free = far_from_fingers(pix, uv, radius)
        n_free = int(np.count_nonzero(free))
        visible = n_free / considered
        if n_free >= 24:  # else the palm is all but hidden: keep what there is
            ok &= free
            considered -= len(free) - n_free
    pix, z = pix[ok], z[ok]
    pts = deproject(k, pix[:, 0], pix[:, 1], z)
    return pts, float(len(z) / max(considered, 1)), visible


def knuckle_gap(z: F64, rays: F64, c: F64, n: F64) -> float:
    """Median distance (m, along z) between the depth ``z`` at palm landmarks (``patch_depth``,
    0 = none) and the skin plane (point ``c``, normal ``n``) on their rays; 0 when none has
    depth. A plane fitted to something else than the palm (a thumb or fingers across it)
    misses the knuckles."""
    ok = z > 0
    if not ok.any():
        return 0.0
    r = rays[ok]
    on_plane = (np.dot(c, n) / (r @ n)) * r[:, 2]
    return median(np.abs(z[ok] - on_plane))
