"""Robot-side messages: joint targets and states, body state, e-stop, safety state."""

from __future__ import annotations

from enum import StrEnum
from typing import Annotated

from pydantic import Field, StrictBool, field_validator

from hyperpalm_schemas.base import Message, Vec3
from hyperpalm_schemas.control import InputSource

LEGS: tuple[str, ...] = ("fl", "fr", "rl", "rr")
"""Front-left, front-right, rear-left, rear-right."""
JOINTS_PER_LEG: tuple[str, ...] = ("hip", "upper", "lower")
JOINT_NAMES: tuple[str, ...] = tuple(f"{leg}_{j}" for leg in LEGS for j in JOINTS_PER_LEG)
"""The 12 joints in message order: fl_hip, fl_upper, fl_lower, fr_hip, ..."""

JointVector = Annotated[
    list[Annotated[float, Field(ge=-6.3, le=6.3)]],
    Field(min_length=len(JOINT_NAMES), max_length=len(JOINT_NAMES)),
]


class JointTargets(Message):
    """12 joint position targets in rad, in JOINT_NAMES order, from one commander."""

    names: tuple[str, ...] = JOINT_NAMES
    positions_rad: JointVector
    commander: str = Field(min_length=1, max_length=64, description="who sends these (lease)")
    input_source: InputSource = Field(
        default=InputSource.UNKNOWN, description="the camera source of the command in force"
    )
    armed: StrictBool = Field(
        default=True,
        description="the commander obeys motion commands; false: it holds the stance until a "
        "fresh operator intent (a stop once the robot is ready)",
    )

    @field_validator("names")
    @classmethod
    def _names(cls, names: tuple[str, ...]) -> tuple[str, ...]:
        if tuple(names) != JOINT_NAMES:
            raise ValueError("joint names must be JOINT_NAMES in order")
        return tuple(names)


class JointStates(Message):
    """Measured joint positions (rad), velocities (rad/s) and efforts (N·m)."""

    names: tuple[str, ...] = JOINT_NAMES
    positions_rad: JointVector
    velocities_rps: Annotated[list[float], Field(min_length=12, max_length=12)]
    efforts_nm: Annotated[list[float], Field(min_length=12, max_length=12)]
    torque_enabled: StrictBool

    @field_validator("names")
    @classmethod
    def _names(cls, names: tuple[str, ...]) -> tuple[str, ...]:
        if tuple(names) != JOINT_NAMES:
            raise ValueError("joint names must be JOINT_NAMES in order")
        return tuple(names)


class BodyState(Message):
    """The body's measured pose in the world frame (sim ground truth or an estimator).

    An IMU alone measures only the orientation: it publishes position and velocity as zeros
    with ``position_measured`` / ``velocity_measured`` false, and consumers must not use them.
    """

    position_m: Vec3
    quaternion_wxyz: tuple[float, float, float, float]
    euler_deg: Vec3 = Field(description="roll, pitch, yaw")
    velocity_mps: Vec3 = (0.0, 0.0, 0.0)
    fallen: StrictBool = False
    position_measured: StrictBool = True
    velocity_measured: StrictBool = True


class EStop(Message):
    """Latch the emergency stop. Anyone on the robot link may send it."""

    reason: str = Field(default="", max_length=200)


class EStopReset(Message):
    """Clear a latched e-stop. Only the operator may send it, and only on purpose.

    It names the latch it clears (``SafetyState.latch_id``), so a reset recorded or sent for an
    earlier e-stop can never clear a later one, whatever its stamp.
    """

    reason: str = Field(default="", max_length=200)
    confirm: StrictBool = Field(description="must be true; a reset is never implied")
    latch_id: str = Field(
        default="", max_length=64, description="the latched e-stop this clears; '' clears none"
    )


class SafetyLayer(StrEnum):
    """Which layer of the servo bridge's safety chain acted last."""

    NONE = "none"
    REJECT = "reject"
    CLAMP = "clamp"
    RATE_LIMIT = "rate_limit"
    WATCHDOG_HOLD = "watchdog_hold"
    WATCHDOG_SIT = "watchdog_sit"
    TORQUE_OFF = "torque_off"
    ESTOP = "estop"
    STARTUP_RAMP = "startup_ramp"
    LEASE = "lease"


_INTERRUPTING = (
    SafetyLayer.ESTOP,
    SafetyLayer.TORQUE_OFF,
    SafetyLayer.STARTUP_RAMP,
    SafetyLayer.WATCHDOG_SIT,
)


class SafetyState(Message):
    """The servo bridge's safety state: which layer acted and why."""

    estopped: StrictBool
    torque_enabled: StrictBool
    layer: SafetyLayer
    reason: str = Field(default="", max_length=200)
    lease_holder: str = Field(default="", max_length=64)
    rejected: int = Field(default=0, ge=0)
    clamped: int = Field(default=0, ge=0)
    latch_id: str = Field(
        default="", max_length=64, description="id of the latched e-stop (a reset must name it)"
    )
    commander_armed: StrictBool = Field(
        default=True,
        description="the lease holder's last targets say it obeys motion; false: it waits for "
        "a stop, so the operator side must stop and re-engage",
    )

    @property
    def following(self) -> bool:
        """Torque on, no e-stop, and the servos tracking their commander's targets right now
        (not held, sitting, ramping, or refusing a message)."""
        return (
            self.torque_enabled
            and not self.estopped
            and self.layer in (SafetyLayer.NONE, SafetyLayer.CLAMP, SafetyLayer.RATE_LIMIT)
        )

    @property
    def interrupted(self) -> bool:
        """The robot stopped following altogether (e-stop, torque off, watchdog sit, a start-up
        or hand-over ramp): motion needs a fresh operator intent once it is ready again."""
        return self.estopped or not self.torque_enabled or self.layer in _INTERRUPTING

    @property
    def ready(self) -> bool:
        """Ready for the operator to engage: not interrupted and not holding on its watchdog."""
        return not self.interrupted and self.layer is not SafetyLayer.WATCHDOG_HOLD


class ClockReply(Message):
    """The robot's answer to a clock query: its header stamp is the robot's clock at replying."""
