"""The demo's mode check: fed scripted mode states and body poses, it passes only when each
mode engaged, moved the body its own way, and came to rest after a Close."""

from __future__ import annotations

import math

from hyperpalm_schemas import (
    BodyState,
    ControlMode,
    GestureLabel,
    Header,
    ModePhase,
    ModeState,
    SafetyLayer,
    SafetyState,
)
from hyperpalm_tools.demo_check import ModeCheck, Pose
from hyperpalm_tools.demo_monitor import robot_line, safety_word

RATE = 20  # body samples per second


def state(mode: ControlMode, phase: ModePhase, reason: str = "") -> ModeState:
    return ModeState(
        header=Header.make("modes", 1),
        mode=mode,
        phase=phase,
        active=phase is ModePhase.ACTIVE,
        reason=reason,
        last_gesture=GestureLabel.OPEN,
    )


def drive(
    check: ModeCheck,
    t0: float,
    mode: ControlMode,
    speed: float = 0.0,
    turn: float = 0.0,
    seconds: float = 4.0,
    end: str = "Close: stopped",
    drift_after: float = 0.0,
) -> float:
    """One engagement: ``speed`` m/s forward and ``turn`` deg/s for ``seconds``, then 3 s of
    rest (drifting ``drift_after`` m/s). Returns the time at the end."""
    check.mode(t0, state(mode, ModePhase.ACTIVE, f"Open: {mode} engaged"))
    x = yaw = 0.0
    n = int(seconds * RATE)
    for i in range(n):
        t = t0 + i / RATE
        check.body(Pose(t, x, 0.0, 0.2, 0.0, 0.0, yaw))
        x += speed / RATE
        yaw += turn / RATE
    t1 = t0 + seconds
    check.mode(t1, state(mode, ModePhase.ARMED, end))
    for i in range(3 * RATE):
        t = t1 + i / RATE
        check.body(Pose(t, x, 0.0, 0.2, 0.0, 0.0, yaw))
        x += drift_after / RATE
    return t1 + 3.0


def test_all_three_modes_shown_passes() -> None:
    c = ModeCheck()
    t = drive(c, 0.0, ControlMode.LINEAR, speed=0.15)
    t = drive(c, t, ControlMode.ANGULAR, turn=20.0)
    assert not c.passed() and "both (Three) never engaged" in c.problems()
    drive(c, t, ControlMode.BOTH, speed=0.15, turn=20.0)
    assert c.passed(), c.problems()
    assert c.problems() == []


def test_a_mode_that_does_not_move_its_way_fails() -> None:
    c = ModeCheck()
    t = drive(c, 0.0, ControlMode.LINEAR, turn=30.0)  # rotated, never translated
    t = drive(c, t, ControlMode.ANGULAR, turn=20.0)
    drive(c, t, ControlMode.BOTH, speed=0.15)  # translated, never rotated
    problems = " ".join(c.problems())
    assert not c.passed()
    assert "linear (One) engaged but did not show" in problems
    assert "both (Three) engaged but did not show" in problems
    assert "angular" not in problems


def test_close_must_stop_the_body() -> None:
    c = ModeCheck()
    t = drive(c, 0.0, ControlMode.LINEAR, speed=0.15, drift_after=0.15)  # keeps walking
    t = drive(c, t, ControlMode.ANGULAR, turn=20.0)
    drive(c, t, ControlMode.BOTH, speed=0.15, turn=20.0)
    assert not c.passed()
    (problem,) = c.problems()
    assert problem.startswith("linear (One)") and "rest 0.150 m/s" in problem


def test_a_dropout_is_not_a_close() -> None:
    c = ModeCheck()
    t = drive(c, 0.0, ControlMode.LINEAR, speed=0.15, end="stopped: hand lost")
    t = drive(c, t, ControlMode.ANGULAR, turn=20.0)
    drive(c, t, ControlMode.BOTH, speed=0.15, turn=20.0)
    assert [p.split(" ")[0] for p in c.problems()] == ["linear"]


def test_a_later_engagement_can_show_a_mode() -> None:
    c = ModeCheck()
    t = drive(c, 0.0, ControlMode.LINEAR, speed=0.0)
    t = drive(c, t, ControlMode.LINEAR, speed=0.1)
    t = drive(c, t, ControlMode.ANGULAR, turn=20.0)
    drive(c, t, ControlMode.BOTH, speed=0.15, turn=20.0)
    assert c.passed()


def test_yaw_wraps_around() -> None:
    c = ModeCheck()
    c.mode(0.0, state(ControlMode.ANGULAR, ModePhase.ACTIVE))
    c.body(Pose(0.0, 0, 0, 0.2, 0, 0, 179.0))
    c.body(Pose(0.1, 0, 0, 0.2, 0, 0, -179.0))
    assert math.isclose(c.engagements[0].turn_deg, 2.0)


def test_status_words_read_as_states() -> None:
    def safety(
        layer: SafetyLayer, estopped: bool = False, torque_enabled: bool = True
    ) -> SafetyState:
        return SafetyState(
            header=Header.make("servo_bridge", 1),
            layer=layer,
            estopped=estopped,
            torque_enabled=torque_enabled,
        )

    assert safety_word(safety(SafetyLayer.NONE)) == "safety=ok"
    assert safety_word(safety(SafetyLayer.ESTOP, estopped=True)) == "safety=E-STOPPED"
    assert safety_word(safety(SafetyLayer.STARTUP_RAMP)) == "safety=standing up"
    assert "none" not in safety_word(safety(SafetyLayer.NONE, torque_enabled=False))
    body = BodyState(
        header=Header.make("servo_bridge", 1),
        position_m=(1.0, 2.0, 0.183),
        quaternion_wxyz=(1.0, 0.0, 0.0, 0.0),
        euler_deg=(1.2, -3.4, 45.0),
        velocity_mps=(0.3, 0.4, 0.0),
    )
    assert robot_line(body) == "robot v=0.50m/s h=0.183m rpy=(+1,-3,+45)°"


def test_monitor_feeds_the_check_from_the_bus() -> None:
    """The demo monitor's wiring: mode states and body states off the bus into the check."""
    from hyperpalm_runtime.bus import MemoryBus
    from hyperpalm_schemas import keys, now_ns
    from hyperpalm_tools.demo_monitor import DemoMonitor

    bus = MemoryBus("hp1")
    monitor = DemoMonitor(bus, period_s=3600.0)
    t0 = now_ns() - 60_000_000_000  # in the past: the bus drops what is stamped ahead of now

    def body(t_s: float, x: float, yaw: float) -> BodyState:
        return BodyState(
            header=Header(source="servo_bridge", seq=1, stamp_ns=t0 + int(t_s * 1e9)),
            position_m=(x, 0.0, 0.2),
            quaternion_wxyz=(1.0, 0.0, 0.0, 0.0),
            euler_deg=(0.0, 0.0, yaw),
        )

    try:
        t = 0.0
        for mode, speed, turn in (
            (ControlMode.LINEAR, 0.15, 0.0),
            (ControlMode.ANGULAR, 0.0, 20.0),
            (ControlMode.BOTH, 0.15, 20.0),
        ):
            engaged = state(mode, ModePhase.ACTIVE)
            stamp = engaged.header.model_copy(update={"stamp_ns": t0 + int(t * 1e9)})
            bus.publish(keys.MODE_STATE, engaged.model_copy(update={"header": stamp}))
            x = yaw = 0.0
            for _ in range(80):
                bus.publish(keys.BODY_STATE, body(t, x, yaw))
                monitor.sample()
                t, x, yaw = t + 0.05, x + speed * 0.05, yaw + turn * 0.05
            closed = state(mode, ModePhase.ARMED, "Close: stopped")
            stamp = closed.header.model_copy(update={"stamp_ns": t0 + int(t * 1e9)})
            bus.publish(keys.MODE_STATE, closed.model_copy(update={"header": stamp}))
            for _ in range(60):
                bus.publish(keys.BODY_STATE, body(t, x, yaw))
                monitor.sample()
                t += 0.05
        assert monitor.check.problems() == []
        line = monitor.status_line()
        assert "robot v=" in line and "mode:" in line and "state:" not in line
    finally:
        monitor.close()
