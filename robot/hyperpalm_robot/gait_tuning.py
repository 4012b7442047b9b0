"""The gait's tunable numbers in one place, named as the gait service's settings name them, so
the gait and anything that predicts it (the command preview) build the same controller from the
same values, and a running controller can take new ones (live parameters) without standing up
again.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from hyperpalm_robot.balance import Balance
from hyperpalm_robot.description import ROBOT, RobotDescription
from hyperpalm_robot.gait import GaitParams
from hyperpalm_robot.gait_controller import WALK_REACH_M, GaitController

_TROT = GaitParams()


@dataclass(frozen=True)
class GaitTuning:
    """Trot timing, velocity envelope, slews and limits (the gait settings of the same names)."""

    period_s: float = _TROT.period_s
    duty: float = _TROT.duty
    step_height_m: float = _TROT.step_height_m
    max_vx_mps: float = _TROT.max_vx_mps
    max_vy_mps: float = _TROT.max_vy_mps
    max_yaw_rate_rps: float = _TROT.max_yaw_rate_rps
    accel_mps2: float = _TROT.accel_mps2
    yaw_accel_rps2: float = _TROT.yaw_accel_rps2
    pose_rate_mps: float = 0.15
    pose_rate_rps: float = 1.0
    walk_reach_m: float = WALK_REACH_M
    walk_tilt_rad: float = 0.15
    joint_speed_fraction: float = 0.8

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> GaitTuning:
        """The tuning in ``values`` (e.g. the gait's settings as served on the bus); names it
        does not know are ignored, missing ones keep their defaults."""
        names = {f.name for f in dataclasses.fields(cls)}
        return cls(**{k: float(v) for k, v in values.items() if k in names})

    @property
    def trot(self) -> GaitParams:
        return GaitParams(
            period_s=self.period_s,
            duty=self.duty,
            step_height_m=self.step_height_m,
            max_vx_mps=self.max_vx_mps,
            max_vy_mps=self.max_vy_mps,
            max_yaw_rate_rps=self.max_yaw_rate_rps,
            accel_mps2=self.accel_mps2,
            yaw_accel_rps2=self.yaw_accel_rps2,
        )

    def controller(
        self, balance: Balance | None = None, robot: RobotDescription = ROBOT
    ) -> GaitController:
        """A new controller, standing, with this tuning."""
        c = GaitController(self.trot, robot, balance=balance)
        self.apply(c)
        return c

    def apply(self, c: GaitController) -> None:
        """Retune a running controller: its pose, trot phase and feet go on from where they
        are; the new limits and slews hold from its next step."""
        c.gait.params = self.trot
        c.set_rates(self.pose_rate_mps, self.pose_rate_rps)
        c.walk_reach_m = self.walk_reach_m
        c.walk_tilt_rad = self.walk_tilt_rad
        c.max_joint_speed_rps = self.joint_speed_fraction * c.robot.servo.no_load_speed_rps
