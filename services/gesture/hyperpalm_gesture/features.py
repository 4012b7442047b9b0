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


# --- v2: the paper's 62 plus measures that survive foreshortening and other hands ----------

NUM_FEATURES_V2 = 109
FINGERS: tuple[tuple[int, int, int, int, int], ...] = (
    (0, 1, 2, 3, 4),
    (0, 5, 6, 7, 8),
    (0, 9, 10, 11, 12),
    (0, 13, 14, 15, 16),
    (0, 17, 18, 19, 20),
)
TIP_PAIRS: tuple[tuple[int, int], ...] = (
    (4, 8), (4, 12), (4, 16), (4, 20), (8, 12), (12, 16), (16, 20),
)  # fmt: skip


_CHAINS = np.array(FINGERS)
"""(5, 5) landmark indices of each finger's chain, wrist first."""
_TIPS_A = np.array([i for i, _ in TIP_PAIRS])
_TIPS_B = np.array([j for _, j in TIP_PAIRS])


def _norm(v: Array) -> Array:
    """Euclidean length over the last axis (``np.linalg.norm`` without its per-call checks)."""
    return np.asarray(np.sqrt(np.einsum("...i,...i->...", v, v)), dtype=np.float64)


def joint_bends(q: Array) -> Array:
    """(..., 21, 2) canonical points -> (..., 30): cos and sin of the 15 turns between bones,
    finger by finger (its three cosines, then its three sines).

    A finger's bends are what a gesture is; the bend of a straight finger stays 0 however
    far it tilts out of the image plane, unlike its projected length."""
    v = q[..., _CHAINS[:, 1:], :] - q[..., _CHAINS[:, :-1], :]  # (..., 5 fingers, 4 bones, 2)
    a, b = v[..., :-1, :], v[..., 1:, :]
    den = np.maximum(_norm(a) * _norm(b), 1e-12)
    cos = np.einsum("...i,...i->...", a, b) / den
    sin = (a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]) / den
    return np.stack([cos, sin], axis=-2).reshape(*q.shape[:-2], 30)


def finger_extension(q: Array) -> Array:
    """(..., 21, 2) -> (..., 10): per finger, MCP-to-tip over the finger's bone-path length
    (1 = straight, whatever the tilt), and tip-to-wrist over the longest wrist distance."""
    pts = q[..., _CHAINS[:, 1:], :]  # (..., 5, 4, 2)
    path = _norm(pts[..., 1:, :] - pts[..., :-1, :]).sum(-1)
    chord = _norm(pts[..., -1, :] - pts[..., 0, :])
    reach = _norm(q[..., _CHAINS[:, -1], :])
    return np.concatenate([chord / np.maximum(path, 1e-9), reach], axis=-1)


def tip_gaps(q: Array) -> Array:
    """(..., 21, 2) -> (..., 7): fingertip distances (thumb to each, neighbours)."""
    return _norm(q[..., _TIPS_A, :] - q[..., _TIPS_B, :])


def features_v2(points: npt.ArrayLike) -> npt.NDArray[np.float32]:
    """(..., 21, 2+) -> (..., 109): the 62 paper features, 30 joint bends, 10 extensions,
    7 fingertip gaps. Same invariances as ``features``."""
    q = canonical_points(points)
    flat = q.reshape(*q.shape[:-2], NUM_POINTS * 2)
    parts = [flat, bone_lengths(q), joint_bends(q), finger_extension(q), tip_gaps(q)]
    return np.concatenate(parts, axis=-1).astype(np.float32)


FEATURE_SETS = {"paper": (features, NUM_FEATURES), "v2": (features_v2, NUM_FEATURES_V2)}
