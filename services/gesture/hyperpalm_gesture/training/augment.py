"""Training-time augmentation: other people's hands and other viewpoints, made from real rows.

``augment_2d`` is the paper model's (rotation, scale, mirror, a squash along a random
direction, jitter). ``augment_3d`` lifts each hand to 3-D first (MediaPipe's z where the
source has it, else a z guessed from how short each finger bone looks against its usual
3-D length), changes each finger's length as another person's would be, turns the hand out
of the image plane about a random axis, and projects it back (orthographic; MediaPipe's
landmarks are close to that at arm's length).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from hyperpalm_gesture.features import BONES
from hyperpalm_schemas.rotations import planar_rotation

Array = npt.NDArray[np.float64]

# Median 3-D bone length / 3-D palm length (wrist to middle MCP), from the Sign-Language-
# Digits photos' MediaPipe z (``bone_priors`` prints them); BONES order.
BONE_PRIOR: tuple[float, ...] = (
    0.38, 0.38, 0.33, 0.27,  # thumb
    1.01, 0.41, 0.26, 0.22,  # index
    1.00, 0.44, 0.28, 0.23,  # middle
    0.95, 0.39, 0.27, 0.21,  # ring
    0.88, 0.30, 0.20, 0.18,  # pinky
)  # fmt: skip
PALM_BONES = (0, 4, 8, 12, 16)  # wrist -> CMC/MCP bones: not lifted (the palm stays flat)
PARENTS = np.array([a for a, _ in BONES])
CHILDREN = np.array([b for _, b in BONES])


def normalise(points: Array) -> Array:
    """Wrist at the origin, largest x,y wrist distance 1 (z scaled alike)."""
    p = points - points[:, :1]
    size = np.linalg.norm(p[..., :2], axis=-1).max(axis=1)[:, None, None]
    return p / np.maximum(size, 1e-9)


def lift_z(points: Array) -> Array:
    """(N, 21, 3) normalised points, z NaN where unknown -> z filled where it was NaN.

    A finger bone that looks shorter than its usual 3-D length points towards or away from
    the camera by the missing length; curled fingers of a hand facing the camera come
    towards it, so the guess takes them towards the camera (negative z, as MediaPipe)."""
    p = points.copy()
    missing = ~np.isfinite(p[..., 2]).all(axis=1)
    if not missing.any():
        return p
    q = p[missing]
    palm = np.linalg.norm(q[:, 9, :2] - q[:, 0, :2], axis=-1)
    q[..., 2] = 0.0
    prior = np.asarray(BONE_PRIOR)
    for k, (a, b) in enumerate(BONES):
        if k in PALM_BONES:
            continue
        seen = np.linalg.norm(q[:, b, :2] - q[:, a, :2], axis=-1)
        full = prior[k] * palm
        dz = np.sqrt(np.maximum(full**2 - seen**2, 0.0))
        q[:, b, 2] = q[:, a, 2] - dz
    p[missing] = q
    return p


def vary_fingers(p: Array, rng: np.random.Generator, sigma: float) -> Array:
    """Scale each finger's bones (and each palm bone) by its own factor ~ N(1, sigma)."""
    n = len(p)
    bones = p[:, CHILDREN] - p[:, PARENTS]
    finger = rng.normal(1.0, sigma, (n, 5))
    palm = rng.normal(1.0, sigma / 2, (n, 5))
    factor = np.repeat(finger, 4, axis=1)
    factor[:, list(PALM_BONES)] = palm
    bones = bones * np.clip(factor, 0.6, 1.4)[..., None]
    out = np.zeros_like(p)
    for k, (a, b) in enumerate(BONES):  # parents come before children in BONES
        out[:, b] = out[:, a] + bones[:, k]
    return out


def tilt(
    p: Array, rng: np.random.Generator, max_deg: float, exact_deg: float | None = None
) -> Array:
    """Rotate about a random axis in the image plane by up to ``max_deg`` (or by exactly
    ``exact_deg``, either way round); keeps z, which ``place`` drops."""
    n = len(p)
    phi = rng.uniform(0.0, np.pi, n)
    if exact_deg is None:
        angle = np.deg2rad(rng.uniform(-max_deg, max_deg, n))
    else:
        angle = np.deg2rad(exact_deg) * np.where(rng.random(n) < 0.5, -1.0, 1.0)
    ax = np.stack([np.cos(phi), np.sin(phi), np.zeros(n)], axis=-1)
    c, s = np.cos(angle)[:, None, None], np.sin(angle)[:, None, None]
    k = np.zeros((n, 3, 3))
    k[:, 0, 2], k[:, 1, 2] = ax[:, 1], -ax[:, 0]
    k[:, 2, 0], k[:, 2, 1] = -ax[:, 1], ax[:, 0]
    rot = np.eye(3)[None] + s * k + (1 - c) * (k @ k)  # Rodrigues
    return np.asarray(np.einsum("kij,knj->kni", rot, p), dtype=np.float64)


def place(p: Array, rng: np.random.Generator, cfg: dict[str, Any]) -> Array:
    """In-plane rotation, mirror, scale and position in pixels (x,y only)."""
    n = len(p)
    xy = p[..., :2] + rng.normal(0.0, cfg["jitter"], p[..., :2].shape)
    theta = np.deg2rad(rng.uniform(-cfg["rotation_deg"], cfg["rotation_deg"], n))
    xy = np.einsum("kij,knj->kni", planar_rotation(theta), xy)
    mirror = np.where(rng.random(n) < cfg["mirror_p"], -1.0, 1.0)
    xy[..., 0] *= mirror[:, None]
    s_lo, s_hi = cfg["scale"]
    scale = rng.uniform(s_lo, s_hi, n)[:, None, None] * 200.0
    return np.asarray(xy * scale + rng.uniform(0, 400, (n, 1, 2)), dtype=np.float64)


def augment_2d(points: Array, rng: np.random.Generator, cfg: dict[str, Any]) -> Array:
    """The paper model's augmentation: squash along a random direction, then ``place``."""
    n = len(points)
    p = normalise(points[..., :2])
    phi = rng.uniform(0, np.pi, n)
    lo, hi = cfg["foreshorten"]
    squash = rng.uniform(lo, hi, n)
    u = np.stack([np.cos(phi), np.sin(phi)], axis=-1)[:, None, :]
    along = (p * u).sum(-1, keepdims=True)
    p = p + (squash[:, None, None] - 1.0) * along * u
    return place(p, rng, cfg)


def augment_3d(points: Array, rng: np.random.Generator, cfg: dict[str, Any]) -> Array:
    """Lift, vary finger lengths, tilt out of plane, project, then ``place``."""
    p = lift_z(normalise(points))
    if cfg.get("finger_sigma", 0.0) > 0:
        p = vary_fingers(p, rng, cfg["finger_sigma"])
    if cfg.get("tilt_deg", 0.0) > 0:
        p = tilt(p, rng, cfg["tilt_deg"])
    return place(normalise(p), rng, cfg)


def bone_priors(points: Array) -> Array:
    """Median 3-D bone length over 3-D palm length, for rows with real z."""
    ok = np.isfinite(points[..., 2]).all(axis=1)
    p = points[ok]
    palm = np.linalg.norm(p[:, 9] - p[:, 0], axis=-1)
    lengths = np.linalg.norm(p[:, CHILDREN] - p[:, PARENTS], axis=-1) / palm[:, None]
    return np.asarray(np.median(lengths, axis=0), dtype=np.float64)
