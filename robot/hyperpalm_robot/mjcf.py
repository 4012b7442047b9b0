"""Generate the MuJoCo model (MJCF) from the robot description; the XML is never kept by hand.

Run ``python -m hyperpalm_robot.mjcf [out.xml]`` to write it out for inspection.
"""

from __future__ import annotations

import sys
from xml.etree import ElementTree as ET

from hyperpalm_robot.description import JOINT_NAMES, LEGS, ROBOT, RobotDescription, side_sign
from hyperpalm_robot.kinematics import standing_angles
from hyperpalm_robot.tree import fmt as _f
from hyperpalm_robot.tree import leg_chain

TIMESTEP_S = 0.002
# Robot geoms collide with the floor only (contype 2 vs conaffinity 1); legs never self-collide.
_ROBOT_CONTACT = {"contype": "2", "conaffinity": "1"}
_VISUAL_ONLY = {"contype": "0", "conaffinity": "0", "group": "1"}


def _sub(parent: ET.Element, tag: str, **attrs: str) -> ET.Element:
    return ET.SubElement(parent, tag, attrs)


def _leg(parent: ET.Element, leg: str, robot: RobotDescription) -> None:
    s = side_sign(leg)
    d, l1, l2 = robot.abduction_offset_m, robot.upper_length_m, robot.lower_length_m
    lim = robot.limits
    servo = robot.servo
    joint_common = {
        "damping": _f(servo.back_emf_damping),
        "armature": _f(servo.armature_kgm2),
        "frictionloss": _f(servo.frictionloss_nm),
        "limited": "true",
    }
    j_hip, j_upper, j_lower, j_foot = leg_chain(leg, robot)
    hip = _sub(parent, "body", name=j_hip.child, pos=_f(*j_hip.xyz))
    _sub(hip, "joint", name=j_hip.name, axis=_f(*j_hip.axis or ()),
         range=_f(lim["hip"].lower_rad, lim["hip"].upper_rad), **joint_common)  # fmt: skip
    _sub(hip, "geom", type="cylinder", size=_f(0.022, d / 2), pos=_f(0, s * d / 2, 0),
         quat="0.7071068 0.7071068 0 0", mass=_f(robot.hip_link_mass_kg), rgba="0.2 0.2 0.2 1",
         **_VISUAL_ONLY)  # fmt: skip

    upper = _sub(hip, "body", name=j_upper.child, pos=_f(*j_upper.xyz))
    _sub(upper, "joint", name=j_upper.name, axis=_f(*j_upper.axis or ()),
         range=_f(lim["upper"].lower_rad, lim["upper"].upper_rad), **joint_common)  # fmt: skip
    _sub(upper, "geom", type="capsule", fromto=_f(0, 0, 0, 0, 0, -l1),
         size=_f(robot.leg_radius_m), mass=_f(robot.upper_mass_kg), rgba="0.85 0.45 0.1 1",
         **_VISUAL_ONLY)  # fmt: skip

    lower = _sub(upper, "body", name=j_lower.child, pos=_f(*j_lower.xyz))
    _sub(lower, "joint", name=j_lower.name, axis=_f(*j_lower.axis or ()),
         range=_f(lim["lower"].lower_rad, lim["lower"].upper_rad), **joint_common)  # fmt: skip
    _sub(lower, "geom", type="capsule", fromto=_f(0, 0, 0, 0, 0, -l2 + robot.foot_radius_m),
         size=_f(robot.leg_radius_m * 0.7), mass=_f(robot.lower_mass_kg * 0.8),
         rgba="0.3 0.3 0.35 1", **_VISUAL_ONLY)  # fmt: skip
    _sub(lower, "geom", name=j_foot.child, type="sphere", pos=_f(*j_foot.xyz),
         size=_f(robot.foot_radius_m), mass=_f(robot.lower_mass_kg * 0.2),
         friction=_f(robot.foot_friction, 0.02, 0.001), rgba="0.1 0.1 0.1 1",
         **_ROBOT_CONTACT)  # fmt: skip
    _sub(lower, "site", name=f"{leg}_foot_site", pos=_f(*j_foot.xyz), size="0.005")


def build_mjcf(robot: RobotDescription = ROBOT) -> str:
    """The complete MJCF document (robot, floor, light, front camera, actuators) as a string."""
    root = ET.Element("mujoco", model="hyperpalm")
    _sub(root, "compiler", angle="radian", autolimits="true", inertiafromgeom="true")
    _sub(root, "option", timestep=_f(TIMESTEP_S), integrator="implicitfast", cone="elliptic",
         impratio="10")  # fmt: skip
    visual = _sub(root, "visual")
    _sub(visual, "global", offwidth=str(max(640, robot.camera.width_px)),
         offheight=str(max(480, robot.camera.height_px)))  # fmt: skip
    _sub(visual, "headlight", ambient="0.4 0.4 0.4", diffuse="0.5 0.5 0.5")
    # Headless rendering is software (llvmpipe) here: no shadow maps, no MSAA, no reflections.
    _sub(visual, "quality", shadowsize="0", offsamples="0")

    asset = _sub(root, "asset")
    _sub(asset, "texture", name="grid", type="2d", builtin="checker", width="256", height="256",
         rgb1="0.55 0.6 0.65", rgb2="0.35 0.4 0.45")  # fmt: skip
    _sub(asset, "material", name="grid", texture="grid", texrepeat="2 2", texuniform="true")
    _sub(asset, "texture", name="sky", type="skybox", builtin="gradient", rgb1="0.6 0.75 0.9",
         rgb2="0.2 0.3 0.4", width="256", height="256")  # fmt: skip

    world = _sub(root, "worldbody")
    _sub(world, "light", name="sun", pos="0 0 3", dir="0 0 -1", directional="true",
         castshadow="false")  # fmt: skip
    _sub(world, "geom", name="floor", type="plane", size="20 20 0.1", material="grid",
         contype="1", conaffinity="1", friction=_f(robot.foot_friction, 0.02, 0.001))  # fmt: skip
    # A few landmarks so the front camera shows motion.
    for i, (x, y) in enumerate(((1.5, 0.4), (2.5, -0.6), (3.5, 0.2), (-1.5, 1.0))):
        _sub(world, "geom", name=f"marker{i}", type="box", size="0.1 0.1 0.15",
             pos=_f(x, y, 0.15), rgba="0.8 0.2 0.2 1", contype="1", conaffinity="1")  # fmt: skip

    lx, ly, lz = robot.body_size_m
    trunk = _sub(world, "body", name="trunk", pos=_f(0, 0, robot.body_height_m))
    _sub(trunk, "freejoint", name="root")
    _sub(trunk, "geom", name="trunk", type="box", size=_f(lx / 2, ly / 2, lz / 2),
         mass=_f(robot.body_mass_kg), rgba="0.9 0.9 0.92 1", **_ROBOT_CONTACT)  # fmt: skip
    _sub(trunk, "site", name="imu", pos="0 0 0", size="0.01")
    cam = robot.camera
    # xyaxes: image x = body -y (right), image y = body +z (up), so the camera looks along +x.
    _sub(trunk, "camera", name="front", pos=_f(*cam.position_m), xyaxes="0 -1 0 0 0 1",
         fovy=_f(cam.fovy_deg))  # fmt: skip
    _sub(world, "camera", name="chase", mode="trackcom", pos="-0.8 -0.6 0.5",
         xyaxes="0.6 -0.8 0 0.3 0.25 0.92")  # fmt: skip
    for leg in LEGS:
        _leg(trunk, leg, robot)

    actuators = _sub(root, "actuator")
    servo = robot.servo
    for name, lim in zip(JOINT_NAMES, robot.joint_limits(), strict=True):
        _sub(actuators, "position", name=name, joint=name, kp=_f(servo.kp_nm_per_rad),
             ctrlrange=_f(lim.lower_rad, lim.upper_rad),
             forcerange=_f(-servo.stall_torque_nm, servo.stall_torque_nm))  # fmt: skip

    sensors = _sub(root, "sensor")
    _sub(sensors, "framequat", name="trunk_quat", objtype="site", objname="imu")
    _sub(sensors, "gyro", name="trunk_gyro", site="imu")

    q_stand = standing_angles(robot)
    keyframes = _sub(root, "keyframe")
    qpos = [0.0, 0.0, robot.body_height_m, 1.0, 0.0, 0.0, 0.0, *q_stand]
    _sub(keyframes, "key", name="stand", qpos=_f(*qpos), ctrl=_f(*q_stand))

    ET.indent(root)
    return ET.tostring(root, encoding="unicode")


def main(argv: list[str] | None = None) -> None:
    args = sys.argv[1:] if argv is None else argv
    xml = build_mjcf()
    if args:
        with open(args[0], "w") as f:
            f.write(xml)
    else:
        sys.stdout.write(xml)


if __name__ == "__main__":
    main()
