"""Hand motion relative to the latched pose -> body command fields (pure, no bus).

Camera frame: x right, y down, z forward (out of the lens). Robot frame: x forward, y left,
z up. ``axis_matrix`` turns one into the other; rotations use the quaternion, so the result
does not depend on the pose service's Euler convention.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from hyperpalm_modes.settings import ModesSettings
from hyperpalm_schemas import BodyCommand, ControlMode, HandPose
from hyperpalm_schemas.rotations import matrix_to_rpy, quat_to_matrix


@dataclass(frozen=True)
class Motion:
    """The nine BodyCommand motion fields; names match the message."""

    vx_mps: float = 0.0
    vy_mps: float = 0.0
    yaw_rate_rps: float = 0.0
    x_m: float = 0.0
    y_m: float = 0.0
    z_m: float = 0.0
    roll_rad: float = 0.0
    pitch_rad: float = 0.0
    yaw_rad: float = 0.0

    def held(self) -> Motion:
        """Zero velocity, same body pose: what a stop holds."""
        return replace(self, vx_mps=0.0, vy_mps=0.0, yaw_rate_rps=0.0)

    def as_fields(self) -> dict[str, float]:
        return {name: getattr(self, name) for name in FIELDS}


FIELDS: tuple[str, ...] = tuple(f.name for f in fields(Motion))
VELOCITIES = ("vx_mps", "vy_mps", "yaw_rate_rps")


def _field_limits() -> dict[str, tuple[float, float]]:
    limits = {}
    for name in FIELDS:
        meta = BodyCommand.model_fields[name].metadata
        bounds: list[Any] = [m.ge for m in meta if hasattr(m, "ge")]
        bounds += [m.le for m in meta if hasattr(m, "le")]
        limits[name] = (float(bounds[0]), float(bounds[1]))
    return limits


FIELD_LIMITS = _field_limits()
"""(min, max) of each field, read from the BodyCommand schema so they never drift apart."""


def clamp_to_fields(m: Motion) -> Motion:
    """Every field inside the schema's limits, and finite, so validation can never fail."""
    out = {}
    for name, (lo, hi) in FIELD_LIMITS.items():
        value = getattr(m, name)
        out[name] = min(hi, max(lo, value)) if math.isfinite(value) else 0.0
    return Motion(**out)


def axis_matrix(x_axis: str, y_axis: str, z_axis: str) -> np.ndarray:
    """Rows: robot x, y, z as signed camera axes, e.g. ("-z", "+x", "-y")."""
    m = np.zeros((3, 3))
    for row, spec in enumerate((x_axis, y_axis, z_axis)):
        m[row, "xyz".index(spec[1])] = -1.0 if spec[0] == "-" else 1.0
    return m


@dataclass(frozen=True)
class HandDelta:
    """The hand's motion since the latch, in the robot frame: metres and rad."""

    dx: float = 0.0
    dy: float = 0.0
    dz: float = 0.0
    droll: float = 0.0
    dpitch: float = 0.0
    dyaw: float = 0.0


def hand_delta(latched: HandPose, now: HandPose, axes: np.ndarray) -> HandDelta:
    """Displacement and rotation of ``now`` relative to ``latched``, in robot axes."""
    dp = axes @ (np.asarray(now.position_m) - np.asarray(latched.position_m))
    # The rotation since the latch, in the camera frame, then re-expressed in robot axes.
    rel = quat_to_matrix(now.quaternion_wxyz) @ quat_to_matrix(latched.quaternion_wxyz).T
    roll, pitch, yaw = (float(a) for a in matrix_to_rpy(axes @ rel @ axes.T))
    return HandDelta(float(dp[0]), float(dp[1]), float(dp[2]), roll, pitch, yaw)


def dead_zone(v: float, dead: float) -> float:
    """Zero inside ±dead, then linear from zero: no step at the edge."""
    return math.copysign(max(abs(v) - dead, 0.0), v)


def _clip(v: float, lim: float) -> float:
    return max(-lim, min(lim, v))


class Mapper:
    """Per-axis gains, dead zones, limits and slew rates from the settings."""

    def __init__(self, s: ModesSettings) -> None:
        self.s = s
        self.axes = axis_matrix(s.robot_x_axis, s.robot_y_axis, s.robot_z_axis)
        self.slew_rates = {
            "vx_mps": s.vx_slew,
            "vy_mps": s.vy_slew,
            "yaw_rate_rps": s.turn_slew,
            "x_m": s.z_slew,
            "y_m": s.z_slew,
            "z_m": s.z_slew,
            "roll_rad": s.roll_slew,
            "pitch_rad": s.pitch_slew,
            "yaw_rad": s.yaw_slew,
        }

    def target(self, mode: ControlMode, d: HandDelta, body: Motion) -> Motion:
        """Where the hand asks the robot to be, given the body pose latched at engage.

        Pose limits are widened to the latched value, so engaging never snaps the body.
        """
        s, out = self.s, body.held()
        if mode in (ControlMode.LINEAR, ControlMode.BOTH):
            out = replace(
                out,
                vx_mps=_clip(s.vx_gain * dead_zone(d.dx, s.vx_dead_m), s.vx_max),
                vy_mps=_clip(s.vy_gain * dead_zone(d.dy, s.vy_dead_m), s.vy_max),
                z_m=_clip(
                    body.z_m + s.z_gain * dead_zone(d.dz, s.z_dead_m), max(s.z_max, abs(body.z_m))
                ),
            )
        if mode in (ControlMode.ANGULAR, ControlMode.BOTH):
            roll_lim = max(s.roll_max, abs(body.roll_rad))
            pitch_lim = max(s.pitch_max, abs(body.pitch_rad))
            yaw_lim = max(s.yaw_max, abs(body.yaw_rad))
            yaw = body.yaw_rad + s.yaw_gain * dead_zone(d.dyaw, s.yaw_dead_rad)
            excess = dead_zone(yaw, yaw_lim)  # the part of the yaw the body cannot take
            out = replace(
                out,
                roll_rad=_clip(
                    body.roll_rad + s.roll_gain * dead_zone(d.droll, s.roll_dead_rad), roll_lim
                ),
                pitch_rad=_clip(
                    body.pitch_rad + s.pitch_gain * dead_zone(d.dpitch, s.pitch_dead_rad), pitch_lim
                ),
                yaw_rad=_clip(yaw, yaw_lim),
                yaw_rate_rps=_clip(s.turn_gain * excess, s.turn_max),
            )
        return clamp_to_fields(out)

    def slew(self, prev: Motion, target: Motion, dt_s: float) -> Motion:
        """Move from ``prev`` towards ``target`` no faster than each axis' slew rate."""
        dt = max(0.0, dt_s)
        out = {}
        for name, rate in self.slew_rates.items():
            p = getattr(prev, name)
            out[name] = p + _clip(getattr(target, name) - p, rate * dt)
        return clamp_to_fields(Motion(**out))
