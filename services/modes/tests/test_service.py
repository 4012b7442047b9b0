"""The service on a MemoryBus: scripted frames in, state and commands out (fake clock)."""

from __future__ import annotations

import itertools
from typing import Any

import pytest

from hyperpalm_modes.state_machine import IDLE, State, active, armed
from hyperpalm_modes.testing import TICK_NS, L, Rig, gesture_msg, moving, pose_msg
from hyperpalm_schemas import ControlMode, GestureLabel, HealthStatus, ModeState, keys

LIN, ANG, BOTH = ControlMode.LINEAR, ControlMode.ANGULAR, ControlMode.BOTH
FWD = (0.0, 0.0, 0.35)  # 15 cm towards the camera from the default (0, 0, 0.5)

# (name, gesture frames, state after): each frame is one gesture with a good pose.
SEQUENCES: list[tuple[str, list[GestureLabel], State]] = [
    ("one arms linear", [L.ONE] * 2, armed(LIN)),
    ("two arms angular", [L.TWO] * 2, armed(ANG)),
    ("three arms both", [L.THREE] * 2, armed(BOTH)),
    ("a single frame is not confirmed", [L.ONE], IDLE),
    ("a None breaks the confirmation", [L.ONE, L.NONE, L.ONE], IDLE),
    ("open with nothing armed", [L.OPEN] * 3, IDLE),
    ("close while idle", [L.CLOSE] * 2, IDLE),
    ("open engages the armed mode", [L.TWO] * 2 + [L.OPEN] * 2, active(ANG)),
    ("switch while armed", [L.ONE] * 2 + [L.THREE] * 2, armed(BOTH)),
    ("close while armed keeps the mode", [L.ONE] * 2 + [L.CLOSE], armed(LIN)),
    ("no switch while active", [L.ONE] * 2 + [L.OPEN] * 2 + [L.TWO] * 3, active(LIN)),
    ("close stops", [L.ONE] * 2 + [L.OPEN] * 2 + [L.CLOSE], armed(LIN)),
    ("switch after close", [L.ONE] * 2 + [L.OPEN] * 2 + [L.CLOSE, L.TWO, L.TWO], armed(ANG)),
    ("re-engage after close", [L.ONE] * 2 + [L.OPEN] * 2 + [L.CLOSE] + [L.OPEN] * 2, active(LIN)),
]


@pytest.mark.parametrize(
    ("frames", "after"), [s[1:] for s in SEQUENCES], ids=[s[0] for s in SEQUENCES]
)
def test_gesture_sequences(frames: list[GestureLabel], after: State) -> None:
    rig = Rig.make()
    for label in frames:
        rig.step(label)
    assert rig.svc.state == after
    state = rig.bus.query(keys.modes_query_key("hp1"), ModeState)
    assert state is not None
    assert (state.phase, state.mode, state.active) == (
        after.phase,
        after.mode,
        after == active(after.mode),
    )


def test_close_stops_in_the_same_tick_and_holds_the_pose() -> None:
    rig = Rig.make()
    rig.engage(L.THREE)
    rig.hold(L.OPEN, 10, pos=(0.0, -0.06, 0.4), quat=(0.9962, 0.0, 0.0, -0.0872))
    driving = rig.take()
    assert driving[-1].vx_mps > 0 and driving[-1].z_m > 0 and driving[-1].roll_rad > 0
    origin = rig.send(L.CLOSE, pose=False)
    rig.tick()
    (stop,) = rig.take()
    assert stop.stop and (stop.vx_mps, stop.vy_mps, stop.yaw_rate_rps) == (0.0, 0.0, 0.0)
    last = driving[-1]
    assert (stop.z_m, stop.roll_rad, stop.yaw_rad) == (last.z_m, last.roll_rad, last.yaw_rad)
    assert stop.header.origin_stamp_ns == origin
    rig.tick(100)
    assert all(c.stop and not moving(c) and c.z_m == last.z_m for c in rig.take())


def test_a_stale_close_still_stops() -> None:
    rig = Rig.make()
    rig.engage()
    rig.send(L.CLOSE, age_ns=10**9)
    rig.tick()
    assert rig.take()[-1].stop
    assert rig.svc.state == armed(LIN)


def test_while_active_one_command_per_tick_with_ttl_and_the_pose_origin() -> None:
    rig = Rig.make(command_ttl_ms=180)
    rig.engage()
    rig.take()
    origin = rig.send(L.OPEN, pos=FWD)
    rig.tick(3)
    cmds = rig.take()
    assert len(cmds) == 3
    assert all(c.ttl_ms == 180 and not c.stop and c.header.origin_stamp_ns == origin for c in cmds)


def test_forward_hand_ramps_to_the_velocity_cap_at_the_slew_rate() -> None:
    rig = Rig.make()
    rig.engage()
    rig.take()
    rig.hold(L.OPEN, 20, pos=FWD)
    vx = [c.vx_mps for c in rig.take()]
    steps = [b - a for a, b in itertools.pairwise(vx)]
    assert max(steps) <= rig.settings.vx_slew * TICK_NS / 1e9 + 1e-9
    assert vx[-1] == pytest.approx(rig.settings.vx_max)


@pytest.mark.parametrize(
    ("frame", "timeout", "reason"),
    [
        (dict(label=L.NONE, hand=False), "hand_lost_timeout_s", "hand_lost"),
        (dict(label=L.NONE), "gesture_none_timeout_s", "gesture_none"),
        (dict(label=L.OPEN, quality=0.2), "low_quality_timeout_s", "low_quality"),
        (dict(label=L.OPEN, age_ns=300_000_000), "hand_lost_timeout_s", "stale"),
        (dict(label=L.OPEN, pose=False), "hand_lost_timeout_s", "hand_lost"),
    ],
    ids=["hand lost", "gesture None", "low quality", "stale input", "no pose"],
)
def test_a_dropout_longer_than_its_timeout_stops(
    frame: dict[str, Any], timeout: str, reason: str
) -> None:
    rig = Rig.make()
    rig.engage()
    rig.hold(L.OPEN, 15, pos=FWD)
    assert rig.take()[-1].vx_mps > 0.1
    limit_ns = getattr(rig.settings, timeout) * 1e9
    start = rig.now
    label = frame.pop("label")
    while rig.svc.state == active(LIN):
        rig.send(label, pos=FWD, **frame)
        rig.tick()
        assert rig.now - start < limit_ns + 3 * TICK_NS + rig.settings.pair_wait_s * 1e9
    cmds = rig.take()
    assert cmds[-1].stop and not any(moving(c) for c in cmds[-1:])
    # Until the stop the velocity only decays: the dropout never drives motion.
    vx = [c.vx_mps for c in cmds]
    assert all(b <= a for a, b in itertools.pairwise(vx))
    assert vx[-2] <= rig.settings.vx_max - 0.1
    assert reason in rig.states()[-1].reason
    assert rig.now - start >= limit_ns - TICK_NS
    if reason == "low_quality":  # and what the pose showed
        assert "pose quality 0.20 < " in rig.states()[-1].reason


def test_a_short_dropout_holds_then_resumes_without_stopping() -> None:
    rig = Rig.make()
    rig.engage()
    rig.hold(L.OPEN, 15, pos=FWD)
    rig.hold(L.NONE, 3, hand=False)  # 120 ms < 250 ms
    rig.hold(L.OPEN, 10, pos=FWD)
    cmds = rig.take()
    assert rig.svc.state == active(LIN)
    assert not any(c.stop for c in cmds)
    assert cmds[-1].vx_mps == pytest.approx(rig.settings.vx_max)


def test_input_gone_silent_stops_after_the_hand_lost_timeout() -> None:
    rig = Rig.make()
    rig.engage()
    rig.hold(L.OPEN, 15, pos=FWD)
    rig.tick(int(rig.settings.hand_lost_timeout_s * 1e9 / TICK_NS) + 2)
    assert rig.svc.state == armed(LIN)
    assert rig.take()[-1].stop


def test_old_input_never_engages_or_drives() -> None:
    rig = Rig.make()
    rig.hold(L.ONE, 2)
    rig.hold(L.OPEN, 5, age_ns=200_000_000)  # header older than max_age_s
    rig.hold(L.OPEN, 5, origin_age_ns=400_000_000)  # camera frame older than max_origin_age_s
    rig.hold(L.OPEN, 5, age_ns=-200_000_000)  # from the future
    assert rig.svc.state == armed(LIN)
    assert not any(moving(c) for c in rig.take())
    rig.engage()
    rig.take()
    rig.hold(L.OPEN, 4, pos=FWD, age_ns=200_000_000)
    assert all(c.vx_mps == 0.0 for c in rig.take())


def test_engage_latches_the_commanded_body_pose_so_nothing_jumps() -> None:
    rig = Rig.make()
    rig.engage(L.ONE)
    rig.hold(L.OPEN, 15, pos=(0.0, -0.08, 0.5))  # raise the body
    height = rig.take()[-1].z_m
    assert height > 0.02
    rig.step(L.CLOSE)
    rig.hold(L.TWO, 2)
    rig.take()
    rig.hold(L.OPEN, 2, pos=(0.2, 0.1, 0.7), quat=(0.9659, 0.2588, 0.0, 0.0))
    first = rig.take()[0]
    assert rig.svc.state == active(ANG)
    assert not first.stop and first.z_m == height
    assert (first.vx_mps, first.yaw_rate_rps, first.roll_rad, first.pitch_rad) == (0.0,) * 4


def test_gesture_and_pose_pair_by_frame_seq() -> None:
    rig = Rig.make()
    rig.hold(L.ONE, 2)
    # Frame 100: gesture first, its pose one tick later; a pose of another frame in between.
    rig.bus.publish(keys.HAND_POSE, pose_msg(99, rig.now, rig.now, quality=0.1))
    rig.bus.publish(keys.GESTURE, gesture_msg(100, L.OPEN, rig.now, rig.now))
    rig.bus.publish(keys.GESTURE, gesture_msg(101, L.OPEN, rig.now, rig.now))
    rig.tick()
    assert rig.svc.state == armed(LIN)
    rig.bus.publish(keys.HAND_POSE, pose_msg(100, rig.now, rig.now))
    rig.bus.publish(keys.HAND_POSE, pose_msg(101, rig.now, rig.now))
    rig.tick()
    assert rig.svc.state == active(LIN)


def test_an_open_whose_pose_never_comes_does_not_engage() -> None:
    rig = Rig.make()
    rig.hold(L.ONE, 2)
    rig.hold(L.OPEN, 4, pose=False)
    assert rig.svc.state == armed(LIN)


def test_inactive_output_is_a_periodic_stop_hold() -> None:
    rig = Rig.make(hold_period_s=0.2)
    rig.tick(50)  # 1 s
    cmds = rig.take()
    assert len(cmds) == 5
    assert all(c.stop and c.ttl_ms == rig.settings.hold_ttl_ms and not moving(c) for c in cmds)


def test_mode_state_on_change_periodically_and_by_query() -> None:
    rig = Rig.make(state_period_s=0.5)
    rig.hold(L.NONE, 10)  # the interlock measures the input and sees the hand down: unblocked
    assert rig.states()[-1].blocked == ""
    n0 = len(rig.states())
    rig.hold(L.TWO, 2)
    assert len(rig.states()) == n0 + 1
    last = rig.states()[-1]
    assert (last.phase, last.mode, last.transitions, last.last_gesture) == ("armed", ANG, 1, L.TWO)
    rig.tick(50)
    assert len(rig.states()) >= n0 + 3
    reply = rig.bus.query(keys.modes_query_key("hp1"), ModeState)
    assert reply is not None and (reply.phase, reply.mode) == ("armed", ANG)


def test_event_log_records_transitions_and_refusals_once() -> None:
    rig = Rig.make(event_log_size=4)
    rig.engage(L.ONE)
    rig.hold(L.TWO, 4)  # refused four times, logged once
    rig.step(L.CLOSE)
    lines = [e.line() for e in rig.svc.clutch.log.entries()]
    assert lines[0].startswith("idle -> armed(linear) on One")
    assert sum("ignored" in ln for ln in lines) == 1
    assert lines[-1].startswith("active(linear) -> armed(linear) on Close [stop]")
    rig.hold(L.THREE, 10)
    assert len(rig.svc.clutch.log.entries()) == 4 and rig.svc.clutch.log.total > 4


def test_armed_without_a_hand_disarms() -> None:
    rig = Rig.make(disarm_after_s=1.0)
    rig.hold(L.ONE, 2)
    rig.hold(L.NONE, 30, hand=False)  # 1.2 s
    assert rig.svc.state == IDLE


def test_health_reports_missing_input() -> None:
    rig = Rig.make()
    assert rig.svc.health()[0] is HealthStatus.DEGRADED
    rig.hold(L.NONE, 10)
    assert rig.svc.health()[0] is HealthStatus.OK
