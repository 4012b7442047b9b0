"""Synthetic hands for the thin classes: the pose simulator's articulated hand, posed as each
gesture (and as other hand shapes, for None), in many poses and from many viewpoints.

The hand is the pose simulator's, ``hyperpalm_hand_model.hand_shape`` (21 joints,
per-finger flexion, thumb swing): no photo and no logged row goes into it, so synthetic rows
can train every leave-one-source-out fold without leaking the held-out source. Each row draws:

- a finger pattern of its class (``PATTERNS``: which of thumb, index, middle, ring, pinky
  are out), an extended finger bent a little, a curled one 65-100° at the knuckle (the
  middle joint 1.2x, the end joint 0.8x, as the simulator does), a tucked or spread thumb;
- its own splay per finger and its own bone lengths (``augment.vary_fingers``), bones first
  put in MediaPipe's proportions (``augment.BONE_PRIOR``);
- a viewpoint: palm or back to the camera, turned out of the image plane about both image
  axes; the training augmentation then tilts, mirrors, turns and places it again.

Rows come out like MediaPipe's: image axes (x right, y down, z towards the camera negative),
normalised, with z, so ``augment.lift_z`` keeps their true depth.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from hyperpalm_gesture.features import BONES
from hyperpalm_gesture.training.augment import BONE_PRIOR, normalise, vary_fingers
from hyperpalm_gesture.training.data import CLOSE, NONE, ONE, OPEN, THREE, TWO, Dataset
from hyperpalm_hand_model import hand_shape
from hyperpalm_schemas.rotations import axis_rotation

Array = npt.NDArray[np.float64]
Pattern = tuple[int, int, int, int, int]  # thumb, index, middle, ring, pinky: 1 = out

SOURCE = "synthetic"
FACING = np.diag([1.0, -1.0, -1.0])
"""Hand axes -> camera axes (x right, y down, z away) for a palm facing the camera, fingers
up."""
PATTERNS: dict[int, tuple[Pattern, ...]] = {
    ONE: ((0, 1, 0, 0, 0),),
    TWO: ((0, 1, 1, 0, 0),),
    THREE: ((0, 1, 1, 1, 0), (1, 1, 1, 0, 0)),  # index+middle+ring, thumb+index+middle
    OPEN: ((1, 1, 1, 1, 1),),
    CLOSE: ((0, 0, 0, 0, 0),),
    NONE: (
        (1, 0, 0, 0, 0),  # thumb up
        (1, 1, 0, 0, 0),  # L
        (0, 1, 0, 0, 1),  # horns
        (1, 1, 0, 0, 1),  # I love you
        (1, 0, 0, 0, 1),  # Y
        (0, 0, 0, 0, 1),  # pinky (ASL I)
        (0, 0, 1, 0, 0),  # middle finger
        (0, 1, 1, 1, 1),  # four, thumb in (00sid's Gear 4)
        (1, 1, 1, 1, 0),  # four with the thumb, pinky in
    ),
}
EXTENDED_DEG = (-8.0, 18.0)  # knuckle flexion of a finger that is out
CURLED_DEG = (65.0, 100.0)  # ... and of one that is in
THUMB_OUT_DEG = (-25.0, 10.0)  # thumb swing about its base towards the palm
THUMB_IN_DEG = (40.0, 75.0)
SPLAY_DEG = 7.0  # extra spread of each finger about its knuckle, either way
VIEW_DEG = 40.0  # out-of-plane turn about each image axis, up to
BACK_P = 0.25  # share of hands showing their back to the camera
FINGER_SIGMA = 0.08
DEFAULT_COUNTS: dict[int, int] = {ONE: 1500, THREE: 1500}  # the thin classes


def mediapipe_proportions(lm: Array) -> Array:
    """The simulator's hand with each bone rescaled to ``BONE_PRIOR`` x its palm length
    (wrist to middle knuckle), so the synthetic hands have MediaPipe's median proportions."""
    palm = float(np.linalg.norm(lm[9] - lm[0]))
    out = np.zeros_like(lm)
    out[0] = lm[0]
    for k, (a, b) in enumerate(BONES):  # parents come before children
        v = lm[b] - lm[a]
        out[b] = out[a] + v / max(float(np.linalg.norm(v)), 1e-12) * BONE_PRIOR[k] * palm
    return out


def splay(lm: Array, rng: np.random.Generator) -> Array:
    """Each finger (index..pinky) turned about its knuckle in the palm plane by its own
    small angle."""
    out = lm.copy()
    for f in range(4):
        base = 5 + 4 * f
        r = axis_rotation(2, np.radians(rng.uniform(-SPLAY_DEG, SPLAY_DEG)))
        out[base + 1 : base + 4] = (out[base + 1 : base + 4] - out[base]) @ r.T + out[base]
    return out


def posed_hand(pattern: Pattern, rng: np.random.Generator) -> Array:
    """(21, 3) hand axes: one draw of ``pattern``'s flexion and splay."""
    lo_hi = {1: EXTENDED_DEG, 0: CURLED_DEG}
    flex = np.array([rng.uniform(*lo_hi[s]) for s in pattern[1:]])
    thumb = rng.uniform(*(THUMB_OUT_DEG if pattern[0] else THUMB_IN_DEG))
    lm = hand_shape(flex_deg=flex, thumb_flex_deg=thumb).landmarks
    return splay(mediapipe_proportions(lm), rng)


def viewpoint(rng: np.random.Generator) -> Array:
    """Hand axes -> camera axes: palm (or back) to the camera, turned about x and y."""
    tx, ty = np.radians(rng.uniform(-VIEW_DEG, VIEW_DEG, 2))
    base = FACING
    if rng.random() < BACK_P:
        base = FACING @ axis_rotation(1, np.pi)  # turned round about the finger axis
    return axis_rotation(1, ty) @ axis_rotation(0, tx) @ base


def synthetic_hands(
    counts: dict[int, int] | None = None, seed: int = 0
) -> tuple[Array, npt.NDArray[np.int64]]:
    """``counts`` {class: rows} -> (N, 21, 3) normalised hands in image axes, (N,) labels."""
    counts = DEFAULT_COUNTS if counts is None else counts
    rng = np.random.default_rng(seed)
    pts: list[Array] = []
    labels: list[int] = []
    for cls, n in sorted(counts.items()):
        patterns = PATTERNS[cls]
        for i in range(n):
            lm = posed_hand(patterns[i % len(patterns)], rng)
            pts.append(lm @ viewpoint(rng).T)
            labels.append(cls)
    if not pts:
        return np.zeros((0, 21, 3)), np.zeros(0, dtype=np.int64)
    p = vary_fingers(normalise(np.stack(pts)), rng, FINGER_SIGMA)
    return normalise(p), np.array(labels, dtype=np.int64)


def synthetic_dataset(cfg: dict[str, Any], seed: int) -> Dataset | None:
    """The synthetic rows a config asks for (``cfg["synthetic"]``: {class name: rows}), as
    one source named ``SOURCE``; None when it asks for none."""
    spec: dict[str, int] = cfg.get("synthetic") or {}
    if not spec:
        return None
    from hyperpalm_gesture.training.data import CLASSES

    counts = {[c.value for c in CLASSES].index(name): n for name, n in spec.items()}
    pts, labels = synthetic_hands(counts, seed)
    n = len(labels)
    return Dataset(
        pts,
        labels,
        np.full(n, SOURCE),
        np.array([f"{SOURCE}:{i}" for i in range(n)]),
    )


def with_synthetic(data: Dataset, cfg: dict[str, Any], seed: int) -> Dataset:
    """``data`` plus the config's synthetic rows (``data`` itself when it has none)."""
    extra = synthetic_dataset(cfg, seed)
    return data if extra is None else Dataset.concat([data, extra])
