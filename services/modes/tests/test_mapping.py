"""The hand-to-command mapping: axes, dead zones, per-mode fields, yaw-to-turn, limits, slew."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hyperpalm_modes.mapping import (
    FIELD_LIMITS,
    HandDelta,
    Mapper,
    Motion,
    axis_matrix,
    clamp_to_fields,
    dead_zone,
    hand_delta,
)
from hyperpalm_modes.settings import ModesSettings
from hyperpalm_modes.testing import pose_msg, quat_axis
from hyperpalm_schemas import BodyCommand, ControlMode, Header

LIN, ANG, BOTH = ControlMode.LINEAR, ControlMode.ANGULAR, ControlMode.BOTH
S = ModesSettings()
AXES = axis_matrix(S.robot_x_axis, S.robot_y_axis, S.robot_z_axis)


Vec = tuple[float, float, float]


def delta(
    pos: Vec = (0.0, 0.0, 0.5),
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0),
    start: Vec = (0.0, 0.0, 0.5),
) -> HandDelta:
    return hand_delta(pose_msg(1, 0, 0, start), pose_msg(2, 0, 0, pos, quat), AXES)


def test_default_axes_are_a_proper_rotation() -> None:
    assert np.linalg.det(AXES) == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("pos", "expect"),
    [
        ((0.0, 0.0, 0.4), (0.1, 0.0, 0.0)),  # towards the camera: forward
        ((0.1, 0.0, 0.5), (0.0, 0.1, 0.0)),  # image right = the operator's left: left
        ((0.0, -0.1, 0.5), (0.0, 0.0, 0.1)),  # image up: up
    ],
)
def test_camera_translation_to_robot_axes(pos: Vec, expect: Vec) -> None:
    d = delta(pos)
    assert (d.dx, d.dy, d.dz) == pytest.approx(expect)


@pytest.mark.parametrize(
    ("axis", "field"),
    [((0.0, 0.0, -1.0), "droll"), ((1.0, 0.0, 0.0), "dpitch"), ((0.0, -1.0, 0.0), "dyaw")],
)
def test_camera_rotation_to_robot_roll_pitch_yaw(axis: Vec, field: str) -> None:
    d = delta(quat=quat_axis(axis, 20.0))
    got = {f: getattr(d, f) for f in ("droll", "dpitch", "dyaw")}
    assert got.pop(field) == pytest.approx(math.radians(20.0))
    assert got == pytest.approx({k: 0.0 for k in got}, abs=1e-9)


def test_rotation_is_relative_to_the_latched_orientation() -> None:
    start = quat_axis((0.0, 1.0, 0.0), 30.0)
    both = quat_axis((0.0, 1.0, 0.0), 40.0)
    d = hand_delta(pose_msg(1, 0, 0, quat=start), pose_msg(2, 0, 0, quat=both), AXES)
    assert d.dyaw == pytest.approx(math.radians(-10.0))


def test_dead_zone_is_continuous() -> None:
    assert dead_zone(0.02, 0.03) == 0.0
    assert dead_zone(0.0300001, 0.03) == pytest.approx(0.0, abs=1e-6)
    assert dead_zone(-0.05, 0.03) == pytest.approx(-0.02)


def test_linear_mode_sets_velocity_and_height_only() -> None:
    m = Mapper(S)
    body = Motion(z_m=0.02, roll_rad=0.1, yaw_rad=-0.1)
    out = m.target(LIN, HandDelta(dx=0.07, dy=-0.05, dz=0.03, droll=0.5, dyaw=0.5), body)
    assert out.vx_mps == pytest.approx(S.vx_gain * (0.07 - S.vx_dead_m))
    assert out.vy_mps == pytest.approx(-S.vy_gain * (0.05 - S.vy_dead_m))
    assert out.z_m == pytest.approx(0.02 + S.z_gain * (0.03 - S.z_dead_m))
    assert (out.roll_rad, out.yaw_rad, out.yaw_rate_rps) == (0.1, -0.1, 0.0)


def test_velocity_is_capped() -> None:
    out = Mapper(S).target(LIN, HandDelta(dx=1.0, dy=-1.0), Motion())
    assert (out.vx_mps, out.vy_mps) == (S.vx_max, -S.vy_max)


def test_angular_mode_sets_roll_pitch_yaw_and_turns_past_the_yaw_limit() -> None:
    m = Mapper(S)
    small = m.target(ANG, HandDelta(dx=0.2, droll=0.3, dpitch=-0.3, dyaw=0.3), Motion())
    assert small.vx_mps == 0.0
    assert small.roll_rad == pytest.approx(S.roll_gain * (0.3 - S.roll_dead_rad))
    assert small.pitch_rad == pytest.approx(-S.pitch_gain * (0.3 - S.pitch_dead_rad))
    assert small.yaw_rad == pytest.approx(S.yaw_gain * (0.3 - S.yaw_dead_rad))
    assert small.yaw_rate_rps == 0.0
    big = m.target(ANG, HandDelta(dyaw=-1.0), Motion())
    assert big.yaw_rad == -S.yaw_max
    excess = S.yaw_gain * (1.0 - S.yaw_dead_rad) - S.yaw_max
    assert big.yaw_rate_rps == pytest.approx(-min(S.turn_gain * excess, S.turn_max))


def test_both_mode_combines() -> None:
    out = Mapper(S).target(BOTH, HandDelta(dx=0.1, droll=0.4), Motion())
    assert out.vx_mps > 0 and out.roll_rad > 0


def test_zero_delta_returns_the_latched_body_pose_even_beyond_the_setting_limits() -> None:
    body = Motion(z_m=0.09, roll_rad=-0.5, pitch_rad=0.45, yaw_rad=0.55, x_m=0.01)
    for mode in (LIN, ANG, BOTH):
        assert Mapper(S).target(mode, HandDelta(), body) == body


def test_clamp_to_fields_makes_every_command_valid() -> None:
    wild = Motion(**{k: 1e9 * (-1) ** i for i, k in enumerate(FIELD_LIMITS)})
    c = clamp_to_fields(wild)
    assert all(abs(v) > 0.05 for v in c.as_fields().values())  # pinned at the limits
    BodyCommand(header=Header(source="t", seq=0, stamp_ns=0), ttl_ms=100, **c.as_fields())
    assert clamp_to_fields(Motion(vx_mps=math.nan)).vx_mps == 0.0


def test_slew_limits_each_axis() -> None:
    m = Mapper(S)
    out = m.slew(Motion(), Motion(vx_mps=0.3, roll_rad=0.3, z_m=0.05), 0.02)
    assert out.vx_mps == pytest.approx(S.vx_slew * 0.02)
    assert out.roll_rad == pytest.approx(S.roll_slew * 0.02)
    assert out.z_m == pytest.approx(S.z_slew * 0.02)
    assert m.slew(out, out, 0.02) == out
