"""The body IK as it was before its scalar rewrite (numpy over the four legs), kept as the
reference the fast path must match."""

from __future__ import annotations

import numpy as np

from hyperpalm_robot.description import LEGS, ROBOT, RobotDescription, side_sign
from hyperpalm_schemas.rotations import rpy_to_matrix

_REACH_MARGIN = 0.998


def _leg_frames(robot: RobotDescription) -> tuple[np.ndarray, np.ndarray]:
    hips = np.array([robot.hip_position(leg) for leg in LEGS])
    return hips, np.array([side_sign(leg) for leg in LEGS])


def _standing_angles(robot: RobotDescription) -> np.ndarray:
    from hyperpalm_robot.kinematics import nominal_feet

    q, _ = body_ik(nominal_feet(robot), np.zeros(3), np.zeros(3), robot)
    return q


def legs_ik(
    feet: np.ndarray, sides: np.ndarray, robot: RobotDescription = ROBOT
) -> tuple[np.ndarray, np.ndarray]:
    """``leg_ik`` for N legs at once: feet (N, 3) in their leg frames, sides (N,) of ±1."""
    p = np.array(feet, dtype=float)
    side = np.asarray(sides, dtype=float)
    d = robot.abduction_offset_m
    l1, l2 = robot.upper_length_m, robot.lower_length_m
    reachable = np.all(np.isfinite(p), axis=1)
    p[~reachable] = np.stack(
        [np.zeros_like(side), side * d, np.full_like(side, -robot.stand_height_m)], axis=1
    )[~reachable]
    px, py, pz = p[:, 0], p[:, 1], p[:, 2]

    # Abduction: the leg plane lies at distance d from the x axis.
    min_h = 0.02
    r2 = py * py + pz * pz
    too_close = r2 < d * d + min_h * min_h
    reachable &= ~too_close
    r2 = np.maximum(r2, d * d + min_h * min_h)
    h = np.sqrt(r2 - d * d)
    q0 = np.arctan2(pz, py) - np.arctan2(-h, side * d)
    q0 = (q0 + np.pi) % (2 * np.pi) - np.pi

    # Sagittal plane: two links, reach clamped to [|l1 - l2| + 3 cm, (l1 + l2) * margin].
    dist = np.hypot(px, h)
    max_reach = (l1 + l2) * _REACH_MARGIN
    min_reach = abs(l1 - l2) + 0.03
    out = (dist > max_reach) | (dist < min_reach)
    reachable &= ~out
    clamped = np.clip(dist, min_reach, max_reach)
    scale = clamped / np.maximum(dist, 1e-9)
    px, h = px * scale, np.where(dist < 1e-9, clamped, h * scale)
    dist = clamped
    cos_knee = np.clip((dist * dist - l1 * l1 - l2 * l2) / (2 * l1 * l2), -1.0, 1.0)
    q2 = -np.arccos(cos_knee)
    q1 = np.arctan2(-px, h) - np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2))

    q = np.stack([q0, q1, q2], axis=1)
    lo = np.array([robot.limits[j].lower_rad for j in ("hip", "upper", "lower")])
    hi = np.array([robot.limits[j].upper_rad for j in ("hip", "upper", "lower")])
    reachable &= np.all((q >= lo - 1e-9) & (q <= hi + 1e-9), axis=1)
    return np.clip(q, lo, hi), reachable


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
    rot = rpy_to_matrix(*(float(a) for a in rpy))
    t = np.asarray(translation, dtype=float)
    hips, sides = _leg_frames(robot)
    feet_body = (np.asarray(feet_stance, dtype=float) - t) @ rot  # rows: R^T (p - t)
    q, ok = legs_ik(feet_body - hips, sides, robot)
    return q.reshape(12), bool(np.all(ok))


def leg_lengths(
    feet_stance: np.ndarray,
    translation: np.ndarray,
    rpy: np.ndarray,
    robot: RobotDescription = ROBOT,
) -> np.ndarray:
    """Hip-to-foot distance (4,) in each leg's plane (the thigh + shank span) for a body pose.

    The knee angle follows from it alone, and its speed blows up as it nears full reach.
    """
    rot = rpy_to_matrix(*(float(a) for a in rpy))
    hips, _ = _leg_frames(robot)
    f = (np.asarray(feet_stance, dtype=float) - np.asarray(translation, dtype=float)) @ rot - hips
    planar_sq = f[:, 1] ** 2 + f[:, 2] ** 2 - robot.abduction_offset_m**2
    return np.sqrt(f[:, 0] ** 2 + np.maximum(planar_sq, 0.0))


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
    q_nom = _standing_angles(robot)
    rpy = np.asarray(rpy, dtype=float)
    targets = np.array(feet_stance, dtype=float)
    q, ok = body_ik(targets, translation, rpy, robot)
    for _ in range(iterations):
        shank_pitch = rpy[1] + (q[1::3] + q[2::3]) - (q_nom[1::3] + q_nom[2::3])
        shank_roll = rpy[0] + q[0::3] - q_nom[0::3]
        shifted = np.array(feet_stance, dtype=float)
        shifted[:, 0] += r * shank_pitch
        shifted[:, 1] -= r * shank_roll
        q, ok = body_ik(shifted, translation, rpy, robot)
    return q, ok
