"""The interface every servo driver implements, and the registry that picks one by name.

Positions are in joint space: rad, JOINT_NAMES order, after calibration (offset, direction).
"""

from __future__ import annotations

import abc
import importlib
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BodyReading:
    """The body's pose as a driver measures it (the sim's ground truth, or an IMU)."""

    position_m: tuple[float, float, float]
    quaternion_wxyz: tuple[float, float, float, float]
    velocity_mps: tuple[float, float, float]


class ServoDriver(abc.ABC):
    """Hardware (or simulation) behind the servo bridge."""

    name: str = "base"

    @abc.abstractmethod
    def open(self) -> None:
        """Connect to the hardware. Torque stays off until ``set_torque(True)``."""

    @abc.abstractmethod
    def read_positions(self) -> np.ndarray | None:
        """Measured joint positions (12,) in rad, or None if this driver cannot read back."""

    @abc.abstractmethod
    def write_positions(self, positions_rad: np.ndarray) -> None:
        """Command all 12 joints at once (sync write where the bus supports it)."""

    @abc.abstractmethod
    def set_torque(self, enabled: bool) -> None:
        """Enable or release every servo."""

    def read_velocities(self) -> np.ndarray | None:
        return None

    def read_efforts(self) -> np.ndarray | None:
        return None

    def body(self) -> BodyReading | None:
        """The body pose, where the driver can measure it."""
        return None

    def camera_jpeg(self) -> bytes | None:
        """A JPEG of the robot's front view, where the driver renders or owns one."""
        return None

    def child_pids(self) -> list[int]:
        """Processes the driver runs (the sim's renderer): their CPU counts as the bridge's."""
        return []

    def close(self) -> None:
        """Release the hardware; torque off first."""


_REGISTRY: dict[str, Callable[..., ServoDriver]] = {}
_MODULES: dict[str, str] = {
    "dry-run": "hyperpalm_servo_bridge.drivers.dry_run",
    "pca9685": "hyperpalm_servo_bridge.drivers.pca9685",
    "feetech": "hyperpalm_servo_bridge.drivers.feetech",
    "dynamixel": "hyperpalm_servo_bridge.drivers.dynamixel",
    "sim": "hyperpalm_servo_bridge.drivers.sim",
}
"""Where each driver lives; imported on first use so no SDK (or mujoco) is needed up front."""


def register(name: str) -> Callable[[Callable[..., ServoDriver]], Callable[..., ServoDriver]]:
    """Class decorator: make a driver constructible by ``create(name, ...)``."""

    def deco(factory: Callable[..., ServoDriver]) -> Callable[..., ServoDriver]:
        _REGISTRY[name] = factory
        return factory

    return deco


def create(name: str, **kwargs: object) -> ServoDriver:
    """Construct the driver registered as ``name``, importing its module on demand."""
    if name not in _REGISTRY and name in _MODULES:
        importlib.import_module(_MODULES[name])
    if name not in _REGISTRY:
        raise KeyError(f"unknown servo driver {name!r}; known: {names()}")
    return _REGISTRY[name](**kwargs)


def names() -> list[str]:
    return sorted(set(_REGISTRY) | set(_MODULES))
