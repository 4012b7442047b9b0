"""Hand axes and the small fits the estimators share (pure numpy).

The camera model is ``hyperpalm_schemas.camera_model``; rotation conversions are in
``hyperpalm_schemas.rotations``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from hyperpalm_pose import lapack
from hyperpalm_schemas.camera_model import Intrinsics

F64 = NDArray[np.float64]

# Landmark indices (MediaPipe hand topology).
WRIST, THUMB_CMC, INDEX_MCP, MIDDLE_MCP, RING_MCP, PINKY_MCP = 0, 1, 5, 9, 13, 17
PALM = (WRIST, INDEX_MCP, MIDDLE_MCP, RING_MCP, PINKY_MCP)
"""The palm's rigid landmarks: they do not move when the fingers flex."""
PALM_INDEX = np.array(PALM)
"""PALM as an index array."""

R_REF: F64 = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
"""Hand axes (columns x, y=fingers, z=palm normal) for a palm facing the camera, fingers up."""


def pixel_rays(k: Intrinsics, uv: F64) -> F64:
    """``k.rays(uv)`` (rays with z = 1 through pixels, (N, 3)), filled in place of stacked."""
    out = np.ones((len(uv), 3))
    out[:, 0] = (uv[:, 0] - k.cx) / k.fx
    out[:, 1] = (uv[:, 1] - k.cy) / k.fy
    return out


def deproject(k: Intrinsics, u: F64, v: F64, z: F64) -> F64:
    """``k.deproject(u, v, z)`` for 1-D arrays: points (N, 3), stored coordinate by coordinate
    (``.T`` is a contiguous (3, N) array, which ``tls_plane`` works on)."""
    out = np.empty((3, len(z)))
    out[0] = (u - k.cx) / k.fx * z
    out[1] = (v - k.cy) / k.fy * z
    out[2] = z
    return out.T


def cross3(a: F64, b: F64) -> F64:
    """Cross product of two 3-vectors (np.cross costs ten times more at this size), on Python
    floats (the same IEEE arithmetic as numpy's scalars, at a third of their cost)."""
    (a0, a1, a2), (b0, b1, b2) = a.tolist(), b.tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def vector_norm(v: F64) -> float:
    """``np.linalg.norm`` of a 1-D vector: its own formula, sqrt(v · v), at a third the cost."""
    return math.sqrt(float(v @ v))


def normalize(v: F64) -> F64:
    n = vector_norm(v)
    return v / n if n > 1e-12 else v


def frame_from_axes(y_dir: F64, normal: F64) -> F64:
    """Right-handed rotation whose z is ``normal`` and whose y is ``y_dir`` made orthogonal."""
    z = normalize(normal)
    y = normalize(y_dir - np.dot(y_dir, z) * z)
    out = np.empty((3, 3))
    out[:, 0], out[:, 1], out[:, 2] = cross3(y, z), y, z
    return out


def palm_normal_sign(points: F64) -> F64:
    """The palm-side normal from landmark geometry (index MCP → pinky MCP × wrist → middle)."""
    across = points[INDEX_MCP] - points[PINKY_MCP]
    along = points[MIDDLE_MCP] - points[WRIST]
    return normalize(cross3(across, along))


def palm_frame(points: F64) -> tuple[F64, F64]:
    """(palm centre, hand axes as columns) of 21 landmarks in any frame: the best plane of the
    wrist and four knuckles, its normal on the palm side (``palm_normal_sign``), y towards the
    middle knuckle. Real palms are not flat; the plane is the least-squares one."""
    palm = points[PALM_INDEX]
    centre = palm.sum(axis=0) / len(palm)  # palm.mean(axis=0), without its wrapper
    normal = lapack.svd(palm - centre)[2][2]
    across = points[INDEX_MCP] - points[PINKY_MCP]
    along = points[MIDDLE_MCP] - points[WRIST]
    if np.dot(normal, cross3(across, along)) < 0:  # palm_normal_sign's side (its scale aside)
        normal = -normal
    return centre, frame_from_axes(points[MIDDLE_MCP] - points[WRIST], normal)


def kabsch(src: F64, dst: F64, w: F64 | None = None) -> tuple[F64, F64]:
    """Rotation R and translation t minimising sum w |R src + t - dst|²."""
    ws = np.full(len(src), 1.0 / len(src)) if w is None else w / w.sum()
    cs, cd = ws @ src, ws @ dst
    h = (src - cs).T @ ((dst - cd) * ws[:, None])
    u, _, vt = lapack.svd(h)
    r = vt.T @ u.T
    if det3(r) < 0:  # a reflection: flip the least certain axis
        r = (vt.T * _FLIP_Z) @ u.T
    return r, cd - r @ cs


_FLIP_Z = np.array([1.0, 1.0, -1.0])


def det3(m: F64) -> float:
    """Determinant of a 3x3 matrix (``np.linalg.det`` costs five times more at this size)."""
    (a, b, c), (d, e, f), (g, h, i) = m.tolist()
    return float(a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g))


def tls_plane(p: F64, w: F64) -> tuple[F64, F64, float, F64]:
    """Weighted total least squares plane: (centroid, unit normal, rms orthogonal residual,
    each point's signed residual)."""
    q = p.T  # (3, N): contiguous for ``deproject``'s points, where numpy is fastest
    ws = w / w.sum()
    c = q @ ws
    d = q - c[:, None]
    cov = (d * ws) @ d.T
    evals, evecs = lapack.eigh(cov)
    n = evecs[:, 0]
    return c, n, math.sqrt(max(float(evals[0]), 0.0)), n @ d
