"""Generate a URDF of the robot from the description, for Foxglove's 3-D panel and RViz.

The link and joint names, joint origins and axes are the MJCF's: both come from
``hyperpalm_robot.tree``. A recorder that publishes one transform per joint (``chain``)
animates the model from joint states.

Run ``python -m hyperpalm_robot.urdf [out.urdf]`` to write it out.
"""

from __future__ import annotations

import math
import sys
from xml.etree import ElementTree as ET

from hyperpalm_robot.description import JOINT_NAMES, LEGS, ROBOT, RobotDescription, side_sign
from hyperpalm_robot.tree import chain
from hyperpalm_robot.tree import fmt as _f


def _rpy(q: tuple[float, float, float, float]) -> tuple[float, float, float]:
    w, x, y, z = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def _visual(link: ET.Element, geometry: ET.Element, xyz: tuple[float, ...], rgba: str) -> None:
    visual = ET.SubElement(link, "visual")
    ET.SubElement(visual, "origin", xyz=_f(*xyz), rpy="0 0 0")
    g = ET.SubElement(visual, "geometry")
    g.append(geometry)
    ET.SubElement(ET.SubElement(visual, "material", name=rgba), "color", rgba=rgba)


def _link(root: ET.Element, name: str, mass: float) -> ET.Element:
    link = ET.SubElement(root, "link", name=name)
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "mass", value=_f(mass))
    i = max(mass, 1e-3) * 1e-4
    ET.SubElement(inertial, "inertia", ixx=_f(i), iyy=_f(i), izz=_f(i), ixy="0", ixz="0", iyz="0")
    return link


def build_urdf(robot: RobotDescription = ROBOT) -> str:
    """The URDF document as a string."""
    root = ET.Element("robot", name="hyperpalm")
    trunk = _link(root, "trunk", robot.body_mass_kg)
    _visual(trunk, ET.Element("box", size=_f(*robot.body_size_m)), (0, 0, 0), "0.9 0.9 0.92 1")
    r = robot.leg_radius_m
    for leg in LEGS:
        s = side_sign(leg)
        d = robot.abduction_offset_m
        hip = _link(root, f"{leg}_hip_link", robot.hip_link_mass_kg)
        _visual(hip, ET.Element("sphere", radius=_f(0.022)), (0, s * d / 2, 0), "0.2 0.2 0.2 1")
        for part, length, mass, rgba in (
            ("upper", robot.upper_length_m, robot.upper_mass_kg, "0.85 0.45 0.1 1"),
            ("lower", robot.lower_length_m, robot.lower_mass_kg, "0.3 0.3 0.35 1"),
        ):
            link = _link(root, f"{leg}_{part}_link", mass)
            shape = ET.Element("cylinder", radius=_f(r), length=_f(length))
            _visual(link, shape, (0, 0, -length / 2), rgba)
        foot = _link(root, f"{leg}_foot", 0.0)
        _visual(
            foot, ET.Element("sphere", radius=_f(robot.foot_radius_m)), (0, 0, 0), "0.1 0.1 0.1 1"
        )
    _link(root, "front_camera", 0.0)
    limits = dict(zip(JOINT_NAMES, robot.joint_limits(), strict=True))
    for j in chain(robot):
        kind = "fixed" if j.axis is None else "revolute"
        el = ET.SubElement(root, "joint", name=j.name, type=kind)
        ET.SubElement(el, "origin", xyz=_f(*j.xyz), rpy=_f(*_rpy(j.quat_wxyz)))
        ET.SubElement(el, "parent", link=j.parent)
        ET.SubElement(el, "child", link=j.child)
        if j.axis is not None:
            ET.SubElement(el, "axis", xyz=_f(*j.axis))
            lim = limits[j.name]
            ET.SubElement(el, "limit", lower=_f(lim.lower_rad), upper=_f(lim.upper_rad),
                          effort=_f(robot.servo.stall_torque_nm),
                          velocity=_f(robot.servo.no_load_speed_rps))  # fmt: skip
    ET.indent(root)
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def main(argv: list[str] | None = None) -> None:
    args = sys.argv[1:] if argv is None else argv
    text = build_urdf()
    if args:
        with open(args[0], "w") as f:
            f.write(text)
    else:
        sys.stdout.write(text)


if __name__ == "__main__":
    main()
