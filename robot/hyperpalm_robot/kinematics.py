"""Closed-form leg kinematics and body-pose IK for the HyperPalm quadruped.

Leg frame: origin on the abduction (hip) axis, axes parallel to the body's (x forward, y left,
z up). Joint conventions, the same on every leg (calibration maps them to the servos):

* hip   rotates about +x; positive swings the foot towards +y.
* upper rotates about +y; positive swings the knee backwards.
* lower rotates about +y relative to the thigh; always negative (the knee bends backwards).

FK:  p = Rx(q0) · [(0, s·d, 0) + Ry(q1) · ((0, 0, -L1) + Ry(q2) · (0, 0, -L2))],  s = ±1 side.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import numpy as np

from hyperpalm_robot.description import (
    LEGS,
    ROBOT,
    RobotDescription,
    side_sign,
)
from hyperpalm_schemas.rotations import axis_rotation

_REACH_MARGIN = 0.998
"""Keep the knee off full extension: the IK is singular there."""


def leg_fk(q: np.ndarray, side: float, robot: RobotDescription = ROBOT) -> np.ndarray:
    """Foot centre (3,) in the leg frame for joint angles q = (hip, upper, lower)."""
    q0, q1, q2 = (float(v) for v in q)
    l1, l2 = robot.upper_length_m, robot.lower_length_m
    x = -l1 * np.sin(q1) - l2 * np.sin(q1 + q2)
    z = -l1 * np.cos(q1) - l2 * np.cos(q1 + q2)
    return axis_rotation(0, q0) @ np.array([x, side * robot.abduction_offset_m, z])


def leg_ik(
    foot: np.ndarray, side: float, robot: RobotDescription = ROBOT
) -> tuple[np.ndarray, bool]:
    """Joint angles (3,) placing the foot at ``foot`` (leg frame), and whether it was reachable.

    An unreachable or non-finite target is clamped: first to the leg's reach, then to the
    joint limits. The result is always finite.
    """
    q, ok = legs_ik(np.asarray(foot, dtype=float)[None, :], np.array([side]), robot)
    return q[0], bool(ok[0])


def legs_ik(
    feet: np.ndarray, sides: np.ndarray, robot: RobotDescription = ROBOT
) -> tuple[np.ndarray, np.ndarray]:
    """``leg_ik`` for N legs at once: feet (N, 3) in their leg frames, sides (N,) of ±1."""
    c = _constants(robot)
    q: list[float] = []
    ok: list[bool] = []
    for (px, py, pz), side in zip(
        np.asarray(feet, dtype=float).tolist(), np.asarray(sides, dtype=float).tolist(), strict=True
    ):
        reached = _leg_ik(px, py, pz, side, c, q)
        ok.append(reached)
    return np.array(q).reshape(-1, 3), np.array(ok, dtype=bool)


@dataclass(frozen=True)
class _Constants:
    """What the IK reads of a robot, as plain floats: the IK runs on Python scalars, which for
    four legs cost a tenth of numpy's per-call overhead."""

    d: float
    l1: float
    l2: float
    stand_height: float
    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    hips: tuple[tuple[float, float, float], ...]
    sides: tuple[float, ...]


@cache
def _constants(robot: RobotDescription) -> _Constants:
    joints = ("hip", "upper", "lower")
    lo = tuple(robot.limits[j].lower_rad for j in joints)
    hi = tuple(robot.limits[j].upper_rad for j in joints)
    return _Constants(
        d=robot.abduction_offset_m,
        l1=robot.upper_length_m,
        l2=robot.lower_length_m,
        stand_height=robot.stand_height_m,
        lo=(float(lo[0]), float(lo[1]), float(lo[2])),
        hi=(float(hi[0]), float(hi[1]), float(hi[2])),
        hips=tuple(tuple(float(v) for v in robot.hip_position(leg)) for leg in LEGS),  # type: ignore[misc]
        sides=tuple(side_sign(leg) for leg in LEGS),
    )


_MIN_H = 0.02
"""The foot stays this far (m) off the abduction axis, in the leg plane."""


def _leg_ik(px: float, py: float, pz: float, side: float, c: _Constants, out: list[float]) -> bool:
    """One leg's joint angles, appended to ``out``; whether the target was reachable."""
    d, l1, l2 = c.d, c.l1, c.l2
    reachable = math.isfinite(px) and math.isfinite(py) and math.isfinite(pz)
    if not reachable:
        px, py, pz = 0.0, side * d, -c.stand_height

    # Abduction: the leg plane lies at distance d from the x axis.
    floor = d * d + _MIN_H * _MIN_H
    r2 = py * py + pz * pz
    if r2 < floor:
        reachable, r2 = False, floor
    h = math.sqrt(r2 - d * d)
    q0 = math.atan2(pz, py) - math.atan2(-h, side * d)
    q0 = (q0 + math.pi) % (2 * math.pi) - math.pi

    # Sagittal plane: two links, reach clamped to [|l1 - l2| + 3 cm, (l1 + l2) * margin].
    dist = math.hypot(px, h)
    max_reach = (l1 + l2) * _REACH_MARGIN
    min_reach = abs(l1 - l2) + 0.03
    if dist > max_reach or dist < min_reach:
        reachable = False
        clamped = min(max(dist, min_reach), max_reach)
        scale = clamped / max(dist, 1e-9)
        px, h = px * scale, (clamped if dist < 1e-9 else h * scale)
        dist = clamped
    cos_knee = min(max((dist * dist - l1 * l1 - l2 * l2) / (2 * l1 * l2), -1.0), 1.0)
    q2 = -math.acos(cos_knee)
    q1 = math.atan2(-px, h) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))

    for j, v in enumerate((q0, q1, q2)):
        lo, hi = c.lo[j], c.hi[j]
        if not (lo - 1e-9 <= v <= hi + 1e-9):
            reachable = False
        out.append(min(max(v, lo), hi))
    return reachable


def _rotation(rpy: np.ndarray) -> tuple[float, ...]:
    """``rpy_to_matrix`` row by row, as nine floats."""
    roll, pitch, yaw = (float(a) for a in rpy)
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return (
        cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,
        sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,
        -sp, cp * sr, cp * cr,
    )  # fmt: skip


def _in_leg_frames(
    feet: list[list[float]], t: tuple[float, float, float], r: tuple[float, ...], c: _Constants
) -> list[tuple[float, float, float]]:
    """Feet from the stance frame into each leg's frame: R^T (p - t) - hip."""
    tx, ty, tz = t
    out = []
    for (fx, fy, fz), (hx, hy, hz) in zip(feet, c.hips, strict=True):
        x, y, z = fx - tx, fy - ty, fz - tz
        out.append(
            (
                x * r[0] + y * r[3] + z * r[6] - hx,
                x * r[1] + y * r[4] + z * r[7] - hy,
                x * r[2] + y * r[5] + z * r[8] - hz,
            )
        )
    return out


def _body_ik(
    feet: list[list[float]], t: tuple[float, float, float], r: tuple[float, ...], c: _Constants
) -> tuple[list[float], bool]:
    q: list[float] = []
    ok = True
    for (px, py, pz), side in zip(_in_leg_frames(feet, t, r, c), c.sides, strict=True):
        ok = _leg_ik(px, py, pz, side, c, q) and ok
    return q, ok


def _vec3(v: np.ndarray) -> tuple[float, float, float]:
    x, y, z = (float(a) for a in np.asarray(v, dtype=float).reshape(3))
    return x, y, z


def nominal_feet(robot: RobotDescription = ROBOT) -> np.ndarray:
    """Foot centres (4, 3) in the body frame for the nominal stance (feet under the leg planes)."""
    feet = []
    for leg in LEGS:
        hx, hy, _ = robot.hip_position(leg)
        feet.append([hx, hy + side_sign(leg) * robot.abduction_offset_m, -robot.stand_height_m])
    return np.array(feet)


def body_ik(
    feet_stance: np.ndarray,
    translation: np.ndarray,
    rpy: np.ndarray,
    robot: RobotDescription = ROBOT,
) -> tuple[np.ndarray, bool]:
    """The 12 joint angles (JOINT_NAMES order) for feet given in the stance frame.

    The stance frame is the nominal body frame (origin at the nominal body centre, level);
    the body sits at ``translation`` with orientation ``rpy`` in it. Returns the angles and
    whether every leg reached its target.
    """
    feet = np.asarray(feet_stance, dtype=float).tolist()
    q, ok = _body_ik(feet, _vec3(translation), _rotation(rpy), _constants(robot))
    return np.array(q), ok


def leg_lengths(
    feet_stance: np.ndarray,
    translation: np.ndarray,
    rpy: np.ndarray,
    robot: RobotDescription = ROBOT,
) -> np.ndarray:
    """Hip-to-foot distance (4,) in each leg's plane (the thigh + shank span) for a body pose.

    The knee angle follows from it alone, and its speed blows up as it nears full reach.
    """
    feet = np.asarray(feet_stance, dtype=float).tolist()
    c = _constants(robot)
    return np.array(_spans(feet, _vec3(translation), _rotation(rpy), c))


def _spans(
    feet: list[list[float]], t: tuple[float, float, float], r: tuple[float, ...], c: _Constants
) -> list[float]:
    d2 = c.d * c.d
    return [
        math.sqrt(x * x + max(y * y + z * z - d2, 0.0)) for x, y, z in _in_leg_frames(feet, t, r, c)
    ]


def max_span_at_height(
    feet_stance: np.ndarray,
    translation: np.ndarray,
    rpy: np.ndarray,
    robot: RobotDescription = ROBOT,
) -> Callable[[float], float]:
    """``max(leg_lengths(...))`` as a function of the body's height alone (x, y and the
    orientation held), for searches over the height: each call costs a few µs."""
    feet = np.asarray(feet_stance, dtype=float).tolist()
    tx, ty, _ = _vec3(translation)
    r = _rotation(rpy)
    c = _constants(robot)
    base = _in_leg_frames(feet, (tx, ty, 0.0), r, c)
    d2 = c.d * c.d
    rx, ry, rz = r[6], r[7], r[8]  # the leg-frame shift per metre of height: R^T e_z

    def span(z: float) -> float:
        return max(
            math.sqrt((x - z * rx) ** 2 + max((y - z * ry) ** 2 + (w - z * rz) ** 2 - d2, 0.0))
            for x, y, w in base
        )

    return span


def max_leg_length(
    feet_stance: np.ndarray,
    translation: np.ndarray,
    rpy: np.ndarray,
    robot: RobotDescription = ROBOT,
) -> float:
    """``max(leg_lengths(...))``, without building an array."""
    feet = np.asarray(feet_stance, dtype=float).tolist()
    return max(_spans(feet, _vec3(translation), _rotation(rpy), _constants(robot)))


@cache
def _leg_frames(robot: RobotDescription) -> tuple[np.ndarray, np.ndarray]:
    hips = np.array([robot.hip_position(leg) for leg in LEGS])
    return hips, np.array([side_sign(leg) for leg in LEGS])


def body_fk(q: np.ndarray, robot: RobotDescription = ROBOT) -> np.ndarray:
    """Foot centres (4, 3) in the body frame for 12 joint angles."""
    feet = []
    for i, leg in enumerate(LEGS):
        foot = leg_fk(np.asarray(q)[3 * i : 3 * i + 3], side_sign(leg), robot)
        feet.append(foot + np.asarray(robot.hip_position(leg)))
    return np.array(feet)


def standing_angles(robot: RobotDescription = ROBOT) -> np.ndarray:
    """The 12 joint angles of the nominal stance."""
    return _standing_angles(robot).copy()


@cache
def _standing_angles(robot: RobotDescription) -> np.ndarray:
    q, _ = body_ik(nominal_feet(robot), np.zeros(3), np.zeros(3), robot)
    return q


def body_ik_rolling(
    feet_stance: np.ndarray,
    translation: np.ndarray,
    rpy: np.ndarray,
    robot: RobotDescription = ROBOT,
    iterations: int = 2,
) -> tuple[np.ndarray, bool]:
    """Like ``body_ik``, but for ball feet that roll on the ground instead of sliding.

    When a shank tilts by Δ about y (or x), a ball foot of radius r rolling without slip moves
    its centre by r·Δ along x (or -r·Δ along y). ``feet_stance`` are then ground points; the
    centre targets are shifted by the roll from the nominal stance, solved by fixed-point
    iteration (the shift is a few mm, so two passes leave well under 0.1 mm).
    """
    r = robot.foot_radius_m
    c = _constants(robot)
    q_nom = _standing_angles(robot).tolist()
    roll, pitch, _ = (float(a) for a in np.asarray(rpy, dtype=float).reshape(3))
    rot, t = _rotation(rpy), _vec3(translation)
    feet = np.asarray(feet_stance, dtype=float).tolist()
    q, ok = _body_ik(feet, t, rot, c)
    for _ in range(iterations):
        shifted = []
        for i, (x, y, z) in enumerate(feet):
            k = 3 * i
            shank_pitch = pitch + (q[k + 1] + q[k + 2]) - (q_nom[k + 1] + q_nom[k + 2])
            shank_roll = roll + q[k] - q_nom[k]
            shifted.append([x + r * shank_pitch, y - r * shank_roll, z])
        q, ok = _body_ik(shifted, t, rot, c)
    return np.array(q), ok
