"""An articulated right hand: 21 joint centres and the capsules/ellipsoid of its surface.

Hand axes: x to the thumb side, y to the fingers, z out of the palm; origin at the palm centre
(the mean of the wrist and four knuckles), which is the pose both the benchmark and the
"robust" estimator report.

A library of its own because two services use it: the pose simulator renders it
(``hyperpalm_pose.sim``), and the gesture training poses it as synthetic hands
(``hyperpalm_gesture.training.synthetic``); a service may not import another, and the contract
package (``hyperpalm_schemas``) holds the messages and keys only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from hyperpalm_schemas.rotations import axis_rotation

F64 = NDArray[np.float64]
PALM = (0, 5, 9, 13, 17)
"""The wrist and the four knuckles (MediaPipe's landmark numbers): the rigid palm."""

# name: (MCP x, MCP y, splay deg, segment lengths, radius), metres.
FINGERS: dict[str, tuple[float, float, float, tuple[float, float, float], float]] = {
    "index": (0.028, 0.040, 6.0, (0.040, 0.024, 0.019), 0.0085),
    "middle": (0.007, 0.045, 0.0, (0.045, 0.028, 0.021), 0.0090),
    "ring": (-0.013, 0.041, -6.0, (0.042, 0.026, 0.020), 0.0085),
    "pinky": (-0.031, 0.033, -13.0, (0.033, 0.020, 0.018), 0.0075),
}
WRIST_XY = (0.007, -0.045)
"""Straight below the middle knuckle: hand y is the wrist → middle-knuckle direction."""
THUMB = np.array([[0.026, -0.030, 0.006], [0.048, -0.006, 0.012], [0.060, 0.016, 0.016],
                  [0.068, 0.036, 0.018]])  # fmt: skip
PALM_HALF_AXES = (0.065, 0.080, 0.0125)
PALM_CLIP = (0.040, 0.052)
"""The palm is the flat middle of a wide ellipsoid, cut to the metacarpal rectangle."""
FOREARM_LENGTH = 0.12


@dataclass(frozen=True)
class HandShape:
    """Landmarks (21, 3) and surface primitives, all in hand axes."""

    landmarks: F64
    capsules: F64
    """(N, 7): end a (3), end b (3), radius."""
    ellipsoids: F64
    """(M, 8): centre (3), half axes (3), clip half-widths (x, y); axis-aligned in hand axes."""


def finger_joints(mcp: F64, splay_deg: float, lengths: tuple[float, ...], flex_deg: F64) -> F64:
    """MCP, PIP, DIP, tip: each joint bends towards the palm side (+z) by its flex angle."""
    s = np.radians(splay_deg)
    d_xy = np.array([-np.sin(s), np.cos(s), 0.0])
    joints = [mcp]
    total = 0.0
    for length, flex in zip(lengths, flex_deg, strict=True):
        total += np.radians(flex)
        step = np.cos(total) * d_xy + np.array([0.0, 0.0, np.sin(total)])
        joints.append(joints[-1] + length * step)
    return np.array(joints)


def hand_shape(
    scale: float = 1.0, flex_deg: F64 | None = None, thumb_flex_deg: float = 0.0
) -> HandShape:
    """The hand with per-finger MCP flex ``flex_deg`` (4,), PIP/DIP following it."""
    flex = np.full(4, 8.0) if flex_deg is None else flex_deg
    lm = np.zeros((21, 3))
    lm[0] = [*WRIST_XY, 0.0]
    c = np.radians(thumb_flex_deg)
    thumb = THUMB.copy()
    # Thumb flexion swings the distal joints towards the palm centre about the CMC.
    rel = thumb[1:] - thumb[0]
    rot = axis_rotation(2, c)
    thumb[1:] = thumb[0] + rel @ rot.T
    lm[1:5] = thumb
    capsules = []
    for i, (name, (x, y, splay, lengths, radius)) in enumerate(FINGERS.items()):
        j = finger_joints(
            np.array([x, y, 0.0]), splay, lengths, flex[i] * np.array([1.0, 1.2, 0.8])
        )
        lm[5 + 4 * i : 9 + 4 * i] = j
        capsules += [[*j[k], *j[k + 1], radius * (1 - 0.08 * k)] for k in range(3)]
        capsules.append([*lm[0], *j[0], 0.011 if name != "pinky" else 0.009])
        del name
    for k in range(3):
        capsules.append([*thumb[k], *thumb[k + 1], 0.012 - 0.0015 * k])
    capsules.append([0.018, -0.036, 0.0, 0.034, -0.008, 0.0, 0.012])  # thenar pad
    capsules.append([*lm[0], WRIST_XY[0], WRIST_XY[1] - FOREARM_LENGTH, -0.004, 0.027])
    centre = lm[list(PALM)].mean(axis=0)
    ell = np.array([[0.0, -0.002, 0.0, *PALM_HALF_AXES, *PALM_CLIP]])
    ell[:, 0:3] -= centre
    lm = (lm - centre) * scale
    caps = np.array(capsules)
    caps[:, 0:3] = (caps[:, 0:3] - centre) * scale
    caps[:, 3:6] = (caps[:, 3:6] - centre) * scale
    caps[:, 6] *= scale
    ell *= scale  # centre, axes and clip all scale
    return HandShape(lm, caps, ell)
