"""Every rotation conversion in HyperPalm, in one convention (pure numpy).

The convention, the one the messages' ``quaternion_wxyz`` and ``euler_deg`` fields use:

- a rotation matrix ``R`` is active: it turns a vector's coordinates in the rotated frame into
  the reference frame's, ``v_ref = R @ v``; its columns are the rotated frame's axes;
- quaternions are Hamilton, scalar first, ``(w, x, y, z)``; ``q`` and ``-q`` are the same
  rotation, and ``matrix_to_quat`` returns the one with ``w >= 0``;
- Euler angles are (roll, pitch, yaw) in radians with ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``:
  intrinsic Z-Y-X (yaw first, then pitch, then roll about the moved axes). Pitch is in
  [-π/2, π/2], roll and yaw in [-π, π].

It lives in the contract package because both sides need it and every package installs it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

F64 = NDArray[np.float64]
Vector = Sequence[float] | NDArray[np.floating]

# Index pairs (i, j) of the plane each axis rotation turns: x turns y→z, y turns z→x, z x→y.
_PLANES = ((1, 2), (2, 0), (0, 1))


def axis_rotation(axis: int, angle_rad: float) -> F64:
    """Rotation by ``angle_rad`` about axis 0 = x, 1 = y or 2 = z (right-handed)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    i, j = _PLANES[axis]
    r = np.eye(3)
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return r


def planar_rotation(angle_rad: float | NDArray[np.floating]) -> F64:
    """The 2-D rotation by ``angle_rad`` (counter-clockwise): z's rotation restricted to x, y.

    An array of angles gives a stack of matrices, shape (..., 2, 2).
    """
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.moveaxis(np.array([[c, -s], [s, c]], dtype=float), (0, 1), (-2, -1))


def rpy_to_matrix(roll: float, pitch: float, yaw: float) -> F64:
    """``Rz(yaw) @ Ry(pitch) @ Rx(roll)`` (radians)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def matrix_to_rpy(r: F64) -> F64:
    """(roll, pitch, yaw) in radians with ``r = Rz(yaw) @ Ry(pitch) @ Rx(roll)``."""
    pitch = math.asin(max(-1.0, min(1.0, -float(r[2, 0]))))
    roll = math.atan2(float(r[2, 1]), float(r[2, 2]))
    yaw = math.atan2(float(r[1, 0]), float(r[0, 0]))
    return np.array([roll, pitch, yaw])


def quat_to_matrix(q: Vector) -> F64:
    """The rotation matrix of quaternion ``(w, x, y, z)``; normalised first."""
    qa = np.asarray(q, dtype=float)
    # on Python floats: the same IEEE arithmetic as numpy's scalars, at a third of the cost
    w, x, y, z = (qa / np.linalg.norm(qa)).tolist()
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_quat(r: F64) -> F64:
    """Unit quaternion ``(w, x, y, z)`` of a rotation matrix, with ``w >= 0``."""
    # Shepperd's method: divide by the largest of the four candidates, never by a small one.
    # On Python floats (the same IEEE arithmetic as numpy's scalars, at a third of the cost).
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = np.asarray(r, dtype=float).tolist()
    t = m00 + m11 + m22
    if t > 0:
        s = math.sqrt(t + 1.0) * 2
        q = np.array([0.25 * s, (m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s])
    elif m00 > m11 and m00 > m22:
        s = math.sqrt(1.0 + m00 - m11 - m22) * 2
        q = np.array([(m21 - m12) / s, 0.25 * s, (m01 + m10) / s, (m02 + m20) / s])
    elif m11 > m22:
        s = math.sqrt(1.0 + m11 - m00 - m22) * 2
        q = np.array([(m02 - m20) / s, (m01 + m10) / s, 0.25 * s, (m12 + m21) / s])
    else:
        s = math.sqrt(1.0 + m22 - m00 - m11) * 2
        q = np.array([(m10 - m01) / s, (m02 + m20) / s, (m12 + m21) / s, 0.25 * s])
    q = q / np.linalg.norm(q)
    return q if q[0] >= 0 else -q


def quat_to_rpy(q: Vector) -> F64:
    """(roll, pitch, yaw) in radians of quaternion ``(w, x, y, z)``."""
    return matrix_to_rpy(quat_to_matrix(q))


def rpy_to_quat(roll: float, pitch: float, yaw: float) -> F64:
    """Unit quaternion ``(w, x, y, z)``, ``w >= 0``, of (roll, pitch, yaw) in radians."""
    return matrix_to_quat(rpy_to_matrix(roll, pitch, yaw))


def axis_angle_to_quat(axis: Vector, angle_rad: float) -> F64:
    """Unit quaternion ``(w, x, y, z)`` of a rotation by ``angle_rad`` about ``axis``."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    half = angle_rad / 2
    return np.array([math.cos(half), *(math.sin(half) * a)])


def quat_multiply(a: Vector, b: Vector) -> F64:
    """Hamilton product ``a ⊗ b``: the rotation ``b`` followed by ``a``."""
    aw, ax, ay, az = (float(v) for v in a)
    bw, bx, by, bz = (float(v) for v in b)
    return np.array(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ]
    )


def rotvec_to_matrix(v: Vector) -> F64:
    """Rotation of ``|v|`` radians about ``v`` (Rodrigues)."""
    va = np.asarray(v, dtype=float)
    th = float(np.linalg.norm(va))
    if th < 1e-12:
        return np.eye(3)
    k = va / th
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(th) * kx + (1 - math.cos(th)) * kx @ kx


def matrix_to_rotvec(r: F64) -> F64:
    """Rotation vector (axis times angle, angle in [0, π]) of a rotation matrix."""
    q = matrix_to_quat(r)
    s = np.linalg.norm(q[1:])
    if s < 1e-12:
        return np.zeros(3)
    return q[1:] / s * 2 * np.arctan2(s, q[0])


def geodesic_deg(a: F64, b: F64) -> float:
    """Angle of the rotation between ``a`` and ``b``, degrees."""
    c = (float(np.trace(a.T @ b)) - 1.0) / 2.0
    # math on the scalar: the same value as np.clip/np.arccos/np.degrees, at half the cost
    return math.degrees(math.acos(min(max(c, -1.0), 1.0)))
