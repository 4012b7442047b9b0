"""Operator-side control messages: the mode state and the body command sent to the robot."""

from __future__ import annotations

from enum import StrEnum

from pydantic import Field, StrictBool

from hyperpalm_schemas.base import Message
from hyperpalm_schemas.hand import GestureLabel


class InputSource(StrEnum):
    """Where the camera frames behind a command came from; real servos move only on live ones."""

    LIVE = "live"
    """A camera looking at a real hand (RealSense, webcam)."""
    SYNTHETIC = "synthetic"
    """The scripted demo hand or a playback file: nobody is at the controls."""
    UNKNOWN = "unknown"
    """Not known yet (no camera info seen): treated as synthetic."""
    NONE = "none"
    """No operator command at all: the gait's own stance."""


class ControlMode(StrEnum):
    """What the hand controls once engaged: selected by One, Two or Three."""

    NONE = "none"
    LINEAR = "linear"
    ANGULAR = "angular"
    BOTH = "both"


class ModePhase(StrEnum):
    """Where the state machine is: nothing armed, armed and waiting for Open, or driving."""

    IDLE = "idle"
    ARMED = "armed"
    ACTIVE = "active"


class ModeState(Message):
    """The modes service's state, sent on every change and periodically."""

    mode: ControlMode
    phase: ModePhase
    active: StrictBool
    last_gesture: GestureLabel
    reason: str = Field(default="", max_length=200, description="why the last transition happened")
    transitions: int = Field(default=0, ge=0)
    blocked: str = Field(
        default="",
        max_length=200,
        description="why the operator cannot engage now (robot not ready, input too slow or "
        "late, clocks apart); '' when an Open may engage",
    )
    no_depth: StrictBool = Field(
        default=False,
        description="driving on poses without depth (a webcam): the no-depth gains and limits",
    )


class BodyCommand(Message):
    """Walking velocity and body pose for the gait service; it expires after ttl_ms.

    Frame: robot x forward, y left, z up; angles in rad. Offsets are relative to the
    nominal standing pose.
    """

    ttl_ms: int = Field(gt=0, le=2000)
    stop: StrictBool = Field(default=False, description="stand still and hold the body pose")
    vx_mps: float = Field(default=0.0, ge=-0.5, le=0.5)
    vy_mps: float = Field(default=0.0, ge=-0.5, le=0.5)
    yaw_rate_rps: float = Field(default=0.0, ge=-2.0, le=2.0)
    x_m: float = Field(default=0.0, ge=-0.1, le=0.1)
    y_m: float = Field(default=0.0, ge=-0.1, le=0.1)
    z_m: float = Field(default=0.0, ge=-0.1, le=0.1)
    roll_rad: float = Field(default=0.0, ge=-0.6, le=0.6)
    pitch_rad: float = Field(default=0.0, ge=-0.6, le=0.6)
    yaw_rad: float = Field(default=0.0, ge=-0.6, le=0.6)
    input_source: InputSource = Field(
        default=InputSource.UNKNOWN, description="the camera source the command derives from"
    )
