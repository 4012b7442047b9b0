"""Leg drawings from joint states: each leg's hip, abduction, knee and foot in the body frame.

Geometry and joint conventions come from hyperpalm_robot (ROBOT and its kinematics), so the
page draws the robot the gait and servo bridge command. The foot is hyperpalm_robot's own FK;
the intermediate points follow the chain that FK documents.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hyperpalm_robot.description import LEGS, ROBOT, RobotDescription, side_sign
from hyperpalm_robot.kinematics import leg_fk
from hyperpalm_schemas.rotations import axis_rotation


def leg_chain(
    q: Sequence[float] | np.ndarray, leg: str, robot: RobotDescription = ROBOT
) -> np.ndarray:
    """(4, 3) body-frame points: hip axis, leg-plane offset, knee, foot."""
    q0, q1, _q2 = (float(v) for v in q)
    side = side_sign(leg)
    hip = np.asarray(robot.hip_position(leg), dtype=float)
    rot = axis_rotation(0, q0)
    offset = rot @ np.array([0.0, side * robot.abduction_offset_m, 0.0])
    knee_in_plane = np.array(
        [-robot.upper_length_m * np.sin(q1), 0.0, -robot.upper_length_m * np.cos(q1)]
    )
    knee = offset + rot @ knee_in_plane
    foot = leg_fk(np.asarray(q, dtype=float), side, robot)
    return np.stack([hip, hip + offset, hip + knee, hip + foot])


def legs_view(positions_rad: Sequence[float], robot: RobotDescription = ROBOT) -> dict[str, object]:
    """JSON-ready drawing data: per-leg chains (m, body frame) and the body box outline."""
    q = np.asarray(positions_rad, dtype=float)
    chains = {
        leg: np.round(leg_chain(q[3 * i : 3 * i + 3], leg, robot), 4).tolist()
        for i, leg in enumerate(LEGS)
    }
    return {"chains": chains, "body_size_m": list(robot.body_size_m), "frame": "body"}
