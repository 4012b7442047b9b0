"""The paper's 62 hand features: 21 canonical x,y plus 20 bone lengths.

The canonical frame removes what a gesture does not depend on, so training rows from any
source and live landmarks land in the same place:
- position: the wrist (landmark 0) is the origin;
- in-plane rotation: the wrist -> middle-finger MCP (landmark 9) direction points up (-y);
- scale: divided by the largest wrist distance of any landmark;
- left/right (and a mirrored camera): x is flipped when the palm triangle wrist, index MCP,
  pinky MCP winds the other way, so a hand and its mirror image give identical features.

The chirality comes from the geometry, not from MediaPipe's handedness: the keypoint CSVs
have none and were logged from mirrored images, so only geometry is consistent across sources.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from hyperpalm_schemas.rotations import planar_rotation

NUM_POINTS = 21
NUM_FEATURES = 62
WRIST, INDEX_MCP, MIDDLE_MCP, PINKY_MCP = 0, 5, 9, 17

# The hand's kinematic tree: five chains of four bones from the wrist.
BONES: tuple[tuple[int, int], ...] = tuple(
    (0 if j == 0 else base + j - 1, base + j) for base in (1, 5, 9, 13, 17) for j in range(4)
)

Array = npt.NDArray[np.float64]


def canonical_points(points: npt.ArrayLike) -> Array:
    """(..., 21, 2+) points -> (..., 21, 2) in the canonical frame described above."""
    p = np.asarray(points, dtype=np.float64)[..., :2]
    if p.shape[-2:] != (NUM_POINTS, 2):
        raise ValueError(f"expected (..., 21, 2) or (..., 21, 3) points, got {p.shape}")
    p = p - p[..., WRIST : WRIST + 1, :]
    up = p[..., MIDDLE_MCP, :]
    angle = np.arctan2(up[..., 0], -up[..., 1])  # angle of the palm axis from image-up
    # rotate by -angle so the palm axis maps onto (0, -1)
    q = np.einsum("...ij,...nj->...ni", planar_rotation(-angle), p)
    a, b = q[..., INDEX_MCP, :], q[..., PINKY_MCP, :]
    cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    flip = np.where(cross < 0.0, -1.0, 1.0)
    q[..., 0] *= flip[..., None]
    scale = np.linalg.norm(q, axis=-1).max(axis=-1)
    return q / np.maximum(scale, 1e-9)[..., None, None]


def bone_lengths(canonical: Array) -> Array:
    """(..., 21, 2) canonical points -> (..., 20) bone lengths in the same units."""
    parents = np.array([a for a, _ in BONES])
    children = np.array([b for _, b in BONES])
    diff = canonical[..., children, :] - canonical[..., parents, :]
    return np.asarray(np.linalg.norm(diff, axis=-1), dtype=np.float64)


def features(points: npt.ArrayLike) -> npt.NDArray[np.float32]:
    """(..., 21, 2+) hand points in any frame of image axes -> (..., 62) float32 features."""
    q = canonical_points(points)
    flat = q.reshape(*q.shape[:-2], NUM_POINTS * 2)
    return np.concatenate([flat, bone_lengths(q)], axis=-1).astype(np.float32)


def is_degenerate(points: npt.ArrayLike) -> bool:
    """True if the hand has no extent (all points on the wrist): no features can be made."""
    p = np.asarray(points, dtype=np.float64)[..., :2]
    return bool(np.linalg.norm(p - p[0], axis=-1).max() < 1e-6)
