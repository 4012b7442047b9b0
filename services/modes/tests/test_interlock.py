"""The interlock in the modes service: a ready robot, a new Open edge, fast and fresh input,
and agreeing clocks, or no motion."""

from __future__ import annotations

from hyperpalm_modes.testing import Rig, moving
from hyperpalm_schemas import (
    CameraInfo,
    ClockReply,
    GestureLabel,
    Header,
    HealthStatus,
    InputSource,
    ModePhase,
    SafetyLayer,
    SafetyState,
    keys,
)

L = GestureLabel


def test_an_estop_stops_driving_and_its_reset_never_restarts_under_a_hand_held_open() -> None:
    rig = Rig.make()
    rig.engage(L.ONE, pos=(0.0, 0.0, 0.5))
    rig.hold(L.OPEN, 10, pos=(0.0, 0.0, 0.35))
    assert any(moving(c) for c in rig.take())
    rig.report(SafetyLayer.ESTOP)
    rig.hold(L.OPEN, 3, pos=(0.0, 0.0, 0.35))
    assert rig.phase is ModePhase.ARMED and "robot not ready" in rig.svc.clutch.reason
    # Reset, the ramp, ready again: the operator's hand stayed open all along.
    for layer in (SafetyLayer.TORQUE_OFF, SafetyLayer.STARTUP_RAMP, SafetyLayer.NONE):
        rig.report(layer)
        rig.hold(L.OPEN, 30, pos=(0.0, 0.0, 0.35))
    assert rig.phase is ModePhase.ARMED
    after = rig.take()
    assert not any(moving(c) for c in after)
    assert all(c.z_m == 0.0 and c.vx_mps == 0.0 for c in after[-5:]), "the body starts neutral"
    assert "new Open" in rig.states()[-1].blocked
    rig.hold(L.CLOSE, 2)  # the operator closes, then opens again: a deliberate new intent
    rig.hold(L.OPEN, 2)
    assert rig.phase is ModePhase.ACTIVE


def test_no_engage_while_the_robot_is_estopped_ramping_or_held() -> None:
    for layer in (SafetyLayer.ESTOP, SafetyLayer.STARTUP_RAMP, SafetyLayer.WATCHDOG_HOLD):
        rig = Rig.make()
        rig.report(layer)
        rig.hold(L.ONE, 3)
        rig.hold(L.OPEN, 5)
        assert rig.phase is ModePhase.ARMED, layer
        assert "Open ignored" in rig.svc.clutch.reason or rig.svc.clutch.reason.endswith("armed")
        assert rig.states()[-1].blocked


def test_a_watchdog_hold_while_driving_keeps_driving_but_an_interruption_stops() -> None:
    rig = Rig.make()
    rig.engage(L.ONE)
    rig.report(SafetyLayer.WATCHDOG_HOLD)  # the gait's loop hiccuped; the bridge holds
    rig.hold(L.OPEN, 10, pos=(0.0, 0.0, 0.35))
    assert rig.phase is ModePhase.ACTIVE
    rig.report(SafetyLayer.WATCHDOG_SIT)
    rig.hold(L.OPEN, 2, pos=(0.0, 0.0, 0.35))
    assert rig.phase is ModePhase.ARMED


def test_a_silent_robot_stops_driving() -> None:
    rig = Rig.make(robot_timeout_s=1.0)
    rig.engage(L.ONE)
    rig.report(None)
    rig.hold(L.OPEN, 40)  # 1.6 s with no safety state
    assert rig.phase is ModePhase.ARMED and "silent" in rig.svc.clutch.reason


def test_slow_landmarks_refuse_engaging_stop_driving_and_degrade_health() -> None:
    rig = Rig.make(min_input_hz=15.0, unsafe_grace_s=0.3)
    rig.hold(L.ONE, 3, ticks=6)  # a frame every 120 ms: about 8 Hz
    rig.hold(L.OPEN, 4, ticks=6)
    assert rig.phase is ModePhase.ARMED
    assert "landmarks" in rig.states()[-1].blocked
    status, detail = rig.svc.health()
    assert status is HealthStatus.DEGRADED and "cannot drive" in detail

    rig = Rig.make(min_input_hz=15.0, unsafe_grace_s=0.3)
    rig.engage(L.ONE)
    rig.hold(L.OPEN, 10)  # 25 Hz: driving
    assert rig.phase is ModePhase.ACTIVE
    rig.hold(L.OPEN, 2, ticks=6)  # one slow stretch shorter than the grace: keeps driving
    assert rig.phase is ModePhase.ACTIVE
    rig.hold(L.OPEN, 6, ticks=6)
    assert rig.phase is ModePhase.ARMED and "landmarks" in rig.svc.clutch.reason


def test_late_frames_refuse_engaging() -> None:
    rig = Rig.make(max_latency_ms=150.0, max_origin_age_s=1.0)
    rig.hold(L.ONE, 3, origin_age_ns=200_000_000)
    rig.hold(L.OPEN, 4, origin_age_ns=200_000_000)
    assert rig.phase is ModePhase.ARMED
    assert "camera to command" in rig.states()[-1].blocked


def test_clocks_far_apart_refuse_driving_and_close_ones_do_not() -> None:
    for offset_ms, engages in ((300.0, False), (3.0, True)):
        rig = Rig.make(max_clock_offset_ms=100.0)

        def reply(offset_ms: float = offset_ms) -> ClockReply:
            from hyperpalm_schemas import now_ns

            stamp = now_ns() + int(offset_ms * 1e6)
            return ClockReply(header=Header(source="servo_bridge", seq=1, stamp_ns=stamp))

        rig.bus.declare_queryable(keys.clock_query_key("hp1"), reply)
        sample = rig.svc.probe_clock_once()
        assert sample is not None and abs(sample.offset_ms - offset_ms) < 20.0
        rig.hold(L.ONE, 3)
        rig.hold(L.OPEN, 3)
        assert (rig.phase is ModePhase.ACTIVE) is engages, offset_ms
        assert ("clock offset" in rig.svc.health()[1]) and (
            (rig.svc.health()[0] is HealthStatus.OK) is engages
        )


def test_commands_say_whether_the_camera_is_live() -> None:
    rig = Rig.make()
    rig.tick(30)
    assert rig.take()[-1].input_source is InputSource.UNKNOWN
    info = CameraInfo(
        header=Header(source="camera", seq=1, stamp_ns=rig.now),
        camera="hand",
        driver="demo",
        width=640,
        height=480,
        fx=600.0,
        fy=600.0,
        cx=320.0,
        cy=240.0,
        has_depth=True,
        fps=30.0,
        input_source=InputSource.SYNTHETIC,
    )
    rig.bus.publish(keys.CAMERA_INFO, info)
    rig.engage(L.ONE)
    rig.hold(L.OPEN, 3)
    assert {c.input_source for c in rig.take()[-3:]} == {InputSource.SYNTHETIC}


def test_a_gait_waiting_for_a_stop_stops_driving_and_the_next_stop_lets_it_arm() -> None:
    # The gait disarmed on something this side never saw (a state lost on a link that came
    # back): the bridge says so, and modes stops, which is the stop the gait waits for.
    rig = Rig.make()
    rig.engage(L.ONE)
    rig.hold(L.OPEN, 5, pos=(0.0, 0.0, 0.35))
    waiting = SafetyState(
        header=Header(source="servo_bridge", seq=2, stamp_ns=rig.now),
        estopped=False,
        torque_enabled=True,
        layer=SafetyLayer.NONE,
        lease_holder="gait",
        commander_armed=False,
    )
    rig.bus.publish(keys.SAFETY_STATE, waiting)
    rig.take()
    rig.hold(L.OPEN, 2, pos=(0.0, 0.0, 0.35))
    assert rig.phase is ModePhase.ARMED and "waits for a stop" in rig.svc.clutch.reason
    assert any(c.stop for c in rig.take())
    rig.report(SafetyLayer.NONE)  # armed again
    rig.hold(L.OPEN, 5, pos=(0.0, 0.0, 0.35))
    assert rig.phase is ModePhase.ARMED, "still needs a new Open"
    rig.hold(L.CLOSE, 1)
    rig.hold(L.OPEN, 2)
    assert rig.phase is ModePhase.ACTIVE
