"""The robot's kinematic tree from the description: one place for link and joint names, joint
origins and axes, shared by the MJCF (simulation), the URDF (Foxglove, RViz) and anything that
publishes one transform per joint.

``trunk`` -> ``<leg>_hip_link`` -> ``<leg>_upper_link`` -> ``<leg>_lower_link`` -> ``<leg>_foot``,
plus the fixed ``front_camera`` (optical frame: x right, y down, z forward).
"""

from __future__ import annotations

from dataclasses import dataclass

from hyperpalm_robot.description import JOINT_NAMES, LEGS, ROBOT, RobotDescription, side_sign

OPTICAL_QUAT_WXYZ = (0.5, -0.5, 0.5, -0.5)
"""Rotation from the body frame (x forward, y left, z up) to a camera's optical frame."""


@dataclass(frozen=True)
class Joint:
    """One joint of the tree: parent and child link, origin in the parent, rotation axis."""

    name: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    axis: tuple[float, float, float] | None
    """None for a fixed joint."""
    quat_wxyz: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)


def leg_chain(leg: str, robot: RobotDescription = ROBOT) -> tuple[Joint, Joint, Joint, Joint]:
    """A leg's hip, upper and lower joints (movable) and its fixed foot, root to tip."""
    s = side_sign(leg)
    d, l1, l2 = robot.abduction_offset_m, robot.upper_length_m, robot.lower_length_m
    return (
        Joint(f"{leg}_hip", "trunk", f"{leg}_hip_link", robot.hip_position(leg), (1, 0, 0)),
        Joint(f"{leg}_upper", f"{leg}_hip_link", f"{leg}_upper_link", (0, s * d, 0), (0, 1, 0)),
        Joint(f"{leg}_lower", f"{leg}_upper_link", f"{leg}_lower_link", (0, 0, -l1), (0, 1, 0)),
        Joint(f"{leg}_foot_joint", f"{leg}_lower_link", f"{leg}_foot", (0, 0, -l2), None),
    )


def chain(robot: RobotDescription = ROBOT) -> list[Joint]:
    """Every joint, movable ones in JOINT_NAMES order first, then the fixed ones."""
    moving: list[Joint] = []
    fixed: list[Joint] = []
    for leg in LEGS:
        *leg_moving, foot = leg_chain(leg, robot)
        moving += leg_moving
        fixed.append(foot)
    fixed.append(
        Joint("front_camera_joint", "trunk", "front_camera", robot.camera.position_m, None,
              OPTICAL_QUAT_WXYZ)
    )  # fmt: skip
    assert [j.name for j in moving] == list(JOINT_NAMES)
    return moving + fixed


def fmt(*values: float) -> str:
    """Numbers as an XML attribute: space-separated, 6 significant digits."""
    return " ".join(f"{v:.6g}" for v in values)
