"""Live settings in the modes service: a set between two ticks changes the mapping at once,
while driving, without a restart; start-only settings are refused."""

from __future__ import annotations

import pytest

from hyperpalm_modes.testing import L, Rig
from hyperpalm_runtime.params import ParamServer
from hyperpalm_runtime.testing import apply_set
from hyperpalm_schemas import ModePhase, ParamReply

FWD = (0.0, 0.0, 0.35)  # 15 cm towards the camera from the default (0, 0, 0.5)


def set_param(rig: Rig, name: str, value: object) -> ParamReply:
    """What the runner does with a set from the bus: queue it, apply it at the tick boundary."""
    return apply_set(ParamServer(rig.svc), name, value)


def test_a_lower_speed_limit_takes_effect_while_driving() -> None:
    rig = Rig.make()
    rig.engage()
    rig.hold(L.OPEN, 30, pos=FWD)
    assert rig.take()[-1].vx_mps == pytest.approx(rig.settings.vx_max)
    reply = set_param(rig, "vx_max", 0.1)
    assert reply.ok and reply.values_json == {"vx_max": "0.1"}
    rig.hold(L.OPEN, 30, pos=FWD)
    assert rig.phase is ModePhase.ACTIVE  # the drive went on
    assert rig.take()[-1].vx_mps == pytest.approx(0.1)


def test_a_wider_dead_zone_stops_the_walk() -> None:
    rig = Rig.make()
    rig.engage()
    rig.hold(L.OPEN, 30, pos=FWD)
    assert set_param(rig, "vx_dead_m", 0.2).ok  # the hand is 15 cm forward: inside it now
    rig.hold(L.OPEN, 40, pos=FWD)
    assert rig.take()[-1].vx_mps == pytest.approx(0.0)


def test_invalid_and_start_only_sets_are_refused() -> None:
    rig = Rig.make()
    bad = set_param(rig, "vx_max", 0.9)
    assert not bad.ok and "less than or equal to 0.5" in bad.error
    axes = set_param(rig, "robot_x_axis", "+x")
    assert not axes.ok and "read at start only" in axes.error
    assert rig.svc.s.vx_max == 0.3 and rig.svc.s.robot_x_axis == "-z"
