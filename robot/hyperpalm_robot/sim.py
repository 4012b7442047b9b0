"""A MuJoCo simulation of the robot built from the generated MJCF (needs the ``sim`` extra).

This is the physics only: no clock, no bus. The servo bridge's "sim" driver runs it in real
time; tests and benchmarks step it as fast as they like. ``mujoco`` is imported here, so import
this module lazily from code that must work without it.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from hyperpalm_robot import jpeg
from hyperpalm_robot.description import JOINT_NAMES, ROBOT, RobotDescription
from hyperpalm_robot.mjcf import build_mjcf
from hyperpalm_schemas.rotations import quat_to_rpy

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco


class RobotSim:
    """The robot on a floor, with position-controlled servos and a front camera."""

    def __init__(self, robot: RobotDescription = ROBOT) -> None:
        self.robot = robot
        self.model = mujoco.MjModel.from_xml_string(build_mjcf(robot))
        self.data = mujoco.MjData(self.model)
        self._qadr = np.array([self.model.joint(n).qposadr[0] for n in JOINT_NAMES])
        self._vadr = np.array([self.model.joint(n).dofadr[0] for n in JOINT_NAMES])
        self._act = np.array([self.model.actuator(n).id for n in JOINT_NAMES])
        self._gain = self.model.actuator_gainprm[:, 0].copy()
        self._bias = self.model.actuator_biasprm[:, :3].copy()
        self._trunk = self.model.body("trunk").id
        self._renderer: Any = None
        self.torque_enabled = True
        self.reset()

    @property
    def timestep_s(self) -> float:
        return float(self.model.opt.timestep)

    @property
    def time_s(self) -> float:
        return float(self.data.time)

    def reset(self) -> None:
        """Standing on the floor at the origin, servos holding the nominal stance."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.keyframe("stand").id)
        mujoco.mj_forward(self.model, self.data)

    def set_targets(self, positions_rad: np.ndarray) -> None:
        """Servo targets (12,) in rad, JOINT_NAMES order; clipped to the joint ranges."""
        q = np.asarray(positions_rad, dtype=float)
        if q.shape != (12,) or not np.all(np.isfinite(q)):
            raise ValueError("need 12 finite joint targets")
        rng = self.model.actuator_ctrlrange[self._act]
        self.data.ctrl[self._act] = np.clip(q, rng[:, 0], rng[:, 1])

    def set_torque(self, enabled: bool) -> None:
        """Torque off zeroes the servos' stiffness; the back-EMF damping stays (motor shorted)."""
        self.torque_enabled = enabled
        scale = 1.0 if enabled else 0.0
        self.model.actuator_gainprm[:, 0] = self._gain * scale
        self.model.actuator_biasprm[:, :3] = self._bias * scale

    def step(self, n: int = 1) -> None:
        mujoco.mj_step(self.model, self.data, nstep=max(0, int(n)))

    def advance(self, seconds: float) -> None:
        """Step physics by (about) ``seconds`` of simulated time."""
        self.step(round(seconds / self.timestep_s))

    def joint_positions(self) -> np.ndarray:
        return self.data.qpos[self._qadr].copy()

    def joint_velocities(self) -> np.ndarray:
        return self.data.qvel[self._vadr].copy()

    def joint_efforts(self) -> np.ndarray:
        return self.data.actuator_force[self._act].copy()

    def body_position(self) -> np.ndarray:
        return self.data.xpos[self._trunk].copy()

    def body_quaternion(self) -> np.ndarray:
        """(w, x, y, z) in the world frame."""
        return self.data.xquat[self._trunk].copy()

    def body_rpy(self) -> np.ndarray:
        """Roll, pitch, yaw (rad) of the trunk, in hyperpalm_schemas.rotations' convention."""
        return quat_to_rpy(self.body_quaternion())

    def body_velocity(self) -> np.ndarray:
        """Linear velocity of the trunk in the world frame (m/s)."""
        return self.data.qvel[:3].copy()

    def render(self, camera: str = "front") -> np.ndarray:
        """An RGB image (H, W, 3) from ``camera``, rendered offscreen (MUJOCO_GL, egl default)."""
        if self._renderer is None:
            cam = self.robot.camera
            self._renderer = mujoco.Renderer(self.model, cam.height_px, cam.width_px)
        self._renderer.update_scene(self.data, camera)
        return np.asarray(self._renderer.render())

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


class Camera:
    """Renders a camera for given joint states, with its own MjData: usable from another thread.

    The GL context belongs to the thread that first renders, so create and use it in one thread.
    """

    def __init__(self, model: Any, name: str = "front", robot: RobotDescription = ROBOT) -> None:
        self.model, self.name = model, name
        self.data = mujoco.MjData(model)
        self._renderer = mujoco.Renderer(model, robot.camera.height_px, robot.camera.width_px)

    def render(self, qpos: np.ndarray) -> np.ndarray:
        self.data.qpos[:] = qpos
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_camlight(self.model, self.data)
        self._renderer.update_scene(self.data, self.name)
        return np.asarray(self._renderer.render())

    def close(self) -> None:
        self._renderer.close()


def encode_jpeg(rgb: np.ndarray, quality: int = 80) -> bytes:
    """JPEG bytes of a render (MuJoCo renders RGB), with the robot side's one encoder."""
    return jpeg.encode_jpeg(rgb, quality, channels="rgb")
