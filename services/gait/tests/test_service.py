"""The gait service on a MemoryBus: targets every tick, TTL, stop, commander, stamps and live
settings."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from hyperpalm_gait.service import GaitService
from hyperpalm_gait.settings import GaitSettings
from hyperpalm_robot.description import ROBOT
from hyperpalm_robot.kinematics import standing_angles
from hyperpalm_runtime.bus import MemoryBus
from hyperpalm_runtime.params import ParamServer
from hyperpalm_runtime.testing import apply_set
from hyperpalm_schemas import (
    BodyCommand,
    Header,
    HealthStatus,
    InputSource,
    JointStates,
    JointTargets,
    ParamReply,
    SafetyLayer,
    SafetyState,
    keys,
)

TICK_NS = 10_000_000
T0 = 5_000_000_000


class Rig:
    """The gait on a MemoryBus; ``ready``: the bridge reports it follows this gait, the joints
    are measured at the stance and a stop has armed it, as after a normal start-up."""

    def __init__(self, ready: bool = True, **settings: object) -> None:
        self.bus = MemoryBus()
        self.service = GaitService(self.bus, GaitSettings(**settings))
        self.now = T0
        self.seq = 0
        self.joints(standing_angles())
        if ready:  # one tick of start-up, whose output the tests do not look at
            self.bridge(SafetyLayer.NONE)
            self.command(stamp_ns=self.now - TICK_NS, stop=True, ttl_ms=1)
            self.service.tick(self.now - TICK_NS)
            assert self.service.armed
            self.bus.sent.clear()

    def joints(self, q: np.ndarray) -> None:
        header = Header(source="servo_bridge", seq=1, stamp_ns=self.now)
        self.bus.publish(
            keys.JOINT_STATES,
            JointStates(
                header=header,
                positions_rad=list(q),
                velocities_rps=[0.0] * 12,
                efforts_nm=[0.0] * 12,
                torque_enabled=True,
            ),
        )

    def bridge(self, layer: SafetyLayer, torque: bool = True, holder: str | None = None) -> None:
        header = Header(source="servo_bridge", seq=1, stamp_ns=self.now)
        state = SafetyState(
            header=header,
            estopped=layer is SafetyLayer.ESTOP,
            torque_enabled=torque and layer is not SafetyLayer.ESTOP,
            layer=layer,
            lease_holder=self.service.commander if holder is None else holder,
        )
        self.bus.publish(keys.SAFETY_STATE, state)

    def command(
        self,
        ttl_ms: int = 200,
        origin: int = 123,
        source: str = "modes",
        stamp_ns: int | None = None,
        **fields: Any,
    ) -> None:
        self.seq += 1
        stamp = self.now if stamp_ns is None else stamp_ns
        header = Header(source=source, seq=self.seq, stamp_ns=stamp, origin_stamp_ns=origin)
        self.bus.publish(keys.BODY_COMMAND, BodyCommand(header=header, ttl_ms=ttl_ms, **fields))

    def tick(self, n: int = 1, **command: Any) -> JointTargets:
        for _ in range(n):
            if command:
                self.command(**command)
            self.service.tick(self.now)
            self.now += TICK_NS
        return self.bus.messages(keys.JOINT_TARGETS)[-1]


def test_publishes_the_stance_every_tick_without_commands() -> None:
    rig = Rig(commander="gait-test")
    rig.tick(25)
    out = rig.bus.messages(keys.JOINT_TARGETS)
    assert len(out) == 25
    assert {m.commander for m in out} == {"gait-test"}
    np.testing.assert_allclose(out[-1].positions_rad, standing_angles(), atol=1e-9)
    assert out[-1].header.origin_stamp_ns == 0


def test_default_commander_is_stable_and_valid() -> None:
    rig = Rig()
    rig.tick(3)
    ids = {m.commander for m in rig.bus.messages(keys.JOINT_TARGETS)}
    assert len(ids) == 1 and next(iter(ids)).startswith("gait-")


def test_origin_stamp_follows_the_command() -> None:
    rig = Rig()
    rig.command(origin=777_000, vx_mps=0.1)
    assert rig.tick().header.origin_stamp_ns == 777_000


def test_walking_moves_the_joints_and_expiry_brings_it_to_a_stand() -> None:
    rig = Rig()
    rig.tick(100, vx_mps=0.2, ttl_ms=200)
    walking = np.array(rig.tick().positions_rad)
    assert rig.service.controller.walking
    assert np.max(np.abs(walking - standing_angles())) > 0.05
    # No new command: after the TTL the robot decelerates and stops between steps.
    seen = [np.array(rig.tick().positions_rad) for _ in range(300)]
    assert not rig.service.controller.walking
    assert rig.service.expired == 1
    np.testing.assert_allclose(seen[-1], standing_angles(), atol=0.02)
    steps = np.abs(np.diff(np.array(seen), axis=0)).max()
    assert steps < 0.08  # rad per 10 ms: slowing down, not snapping to the stance


def test_expiry_returns_the_body_to_neutral_by_default() -> None:
    rig = Rig()
    rig.tick(100, pitch_rad=0.25, stop=True, ttl_ms=200)
    posed = np.array(rig.tick().positions_rad)
    assert np.max(np.abs(posed - standing_angles())) > 0.1
    rig.tick(200)
    np.testing.assert_allclose(rig.tick().positions_rad, standing_angles(), atol=1e-6)


def test_expiry_can_hold_the_pose() -> None:
    rig = Rig(on_expiry="hold")
    posed = np.array(rig.tick(100, pitch_rad=0.25, stop=True, ttl_ms=200).positions_rad)
    held = np.array(rig.tick(200).positions_rad)
    np.testing.assert_allclose(held, posed, atol=1e-6)


def test_stop_holds_pose_without_stepping() -> None:
    rig = Rig()
    rig.tick(200, stop=True, vx_mps=0.3, roll_rad=0.2)
    assert not rig.service.controller.walking
    assert rig.service.controller.pose[3] == pytest.approx(0.2)


def test_extreme_pose_is_clamped_to_limits_never_nan() -> None:
    rig = Rig()
    extreme = {"z_m": 0.1, "pitch_rad": 0.6, "roll_rad": -0.6, "x_m": 0.1, "yaw_rad": 0.6}
    out = rig.tick(200, **extreme, vx_mps=0.5, yaw_rate_rps=2.0)
    q = np.array(out.positions_rad)
    assert np.all(np.isfinite(q))
    for v, lim in zip(q, ROBOT.joint_limits(), strict=True):
        assert lim.lower_rad - 1e-9 <= v <= lim.upper_rad + 1e-9
    # Walking, the body is lowered and its tilt capped, so the legs stay within reach.
    assert rig.service.controller.lowered > 0


def test_a_late_tick_does_not_jump_the_feet() -> None:
    rig = Rig()
    rig.tick(100, vx_mps=0.3, ttl_ms=2000)
    before = np.array(rig.tick(vx_mps=0.3, ttl_ms=2000).positions_rad)
    rig.now += 2_000_000_000  # the loop stalled for 2 s
    rig.command(vx_mps=0.3, ttl_ms=2000)
    after = np.array(rig.tick().positions_rad)
    assert np.abs(after - before).max() < 0.3


def test_settings_come_from_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("HYPERPALM_GAIT_PERIOD_S", "0.5")
    monkeypatch.setenv("HYPERPALM_GAIT_ON_EXPIRY", "hold")
    settings = GaitSettings()
    assert settings.period_s == 0.5 and settings.on_expiry == "hold"
    assert GaitService(MemoryBus(), settings).controller.gait.params.period_s == 0.5


def test_replayed_out_of_order_and_stale_commands_are_ignored() -> None:
    rig = Rig()
    rig.command(vx_mps=0.2)
    first = rig.bus.sent[-1]
    rig.tick(5)
    rig.command(stop=True)
    rig.tick()
    rig.bus.put_raw(*first)  # the old walking command, replayed
    rig.tick(50)
    assert rig.service.refused == 1
    assert not rig.service.controller.walking

    stale = Rig(max_command_age_ms=500.0)
    header = Header(source="modes", seq=1, stamp_ns=stale.now - 1_000_000_000)
    stale.bus.publish(keys.BODY_COMMAND, BodyCommand(header=header, ttl_ms=200, vx_mps=0.2))
    stale.tick(50)
    assert stale.service.refused == 1 and not stale.service.controller.walking


def test_a_restarted_commander_is_accepted() -> None:
    rig = Rig()
    rig.tick(5, vx_mps=0.2)
    rig.seq = 0  # a restarted modes service counts from 1 again; its stamps are newer
    rig.tick(50, vx_mps=0.2)
    assert rig.service.refused == 0 and rig.service.controller.walking


def test_a_new_frame_or_a_stop_is_obeyed_at_once_but_repeats_wait_for_the_tick() -> None:
    rig = Rig()
    assert not rig.service.wants_early_tick(), "nothing new"
    rig.command(origin=1, vx_mps=0.1)
    assert rig.service.wants_early_tick(), "the first command"
    rig.tick()
    rig.command(origin=1, vx_mps=0.1)
    assert not rig.service.wants_early_tick(), "modes repeating the command in force"
    rig.command(origin=2, vx_mps=0.1)
    assert rig.service.wants_early_tick(), "a command from a new camera frame"
    rig.tick()
    rig.command(origin=2, stop=True)
    assert rig.service.wants_early_tick(), "a stop"


def _body_state(rig: Rig, roll_deg: float, age_ms: float = 0.0, fallen: bool = False) -> None:
    from hyperpalm_schemas import BodyState

    header = Header(source="bridge", seq=rig.seq, stamp_ns=rig.now - int(age_ms * 1e6))
    rig.seq += 1
    rig.bus.publish(
        keys.BODY_STATE,
        BodyState(
            header=header,
            position_m=(0.0, 0.0, 0.2),
            quaternion_wxyz=(1.0, 0.0, 0.0, 0.0),
            euler_deg=(roll_deg, 0.0, 0.0),
            fallen=fallen,
        ),
    )


def test_a_fresh_body_state_levels_the_body_and_a_stale_or_fallen_one_is_ignored() -> None:
    open_loop = Rig(balance=False)
    _body_state(open_loop, roll_deg=5.0)
    stance = np.array(open_loop.tick(30).positions_rad)

    rig = Rig()
    for _ in range(30):
        _body_state(rig, roll_deg=5.0)
        leaning = np.array(rig.tick().positions_rad)
    assert np.max(np.abs(leaning - stance)) > 0.01, "the legs push a 5° roll back"
    assert rig.service.controller.balance is not None
    assert rig.service.controller.balance.tilt_correction[0] < 0.0

    for age_ms, fallen in ((200.0, False), (0.0, True)):
        rig = Rig()
        _body_state(rig, roll_deg=5.0, age_ms=age_ms, fallen=fallen)
        np.testing.assert_allclose(rig.tick(30).positions_rad, stance, atol=1e-9)

    rig = Rig(body_state_max_age_ms=50.0)
    _body_state(rig, roll_deg=5.0)
    rig.tick(3)
    assert rig.service.controller.balance is not None
    assert rig.service.controller.balance.tilt_correction[0] < 0.0
    rig.tick(10)  # 100 ms with no new state: back to open loop
    np.testing.assert_allclose(rig.tick().positions_rad, stance, atol=1e-6)


def test_a_wrong_signed_body_state_trips_the_balance_and_the_gait_runs_open_loop() -> None:
    open_loop = Rig(balance=False)
    stance = np.array(open_loop.tick(5).positions_rad)
    rig = Rig()
    for _ in range(150):  # 1.5 s of a body that stays 30° off whatever the legs do
        _body_state(rig, roll_deg=30.0)
        rig.tick()
    assert rig.service.controller.balance is not None
    assert rig.service.controller.balance.tripped
    status, detail = rig.service.health()
    assert status == HealthStatus.DEGRADED and "balance off" in detail
    _body_state(rig, roll_deg=30.0)
    np.testing.assert_allclose(rig.tick(30).positions_rad, stance, atol=1e-6)


def test_a_body_the_legs_are_not_moving_never_trips_the_balance() -> None:
    rig = Rig(commander="gait-test")
    rig.bus.publish(
        keys.SAFETY_STATE,
        SafetyState(
            header=Header(source="servo_bridge", seq=1, stamp_ns=rig.now),
            estopped=True,
            torque_enabled=False,
            layer=SafetyLayer.ESTOP,
            lease_holder="gait-test",
        ),
    )
    for _ in range(300):  # 3 s lying at 30° after an e-stop
        _body_state(rig, roll_deg=30.0)
        rig.tick()
    assert rig.service.controller.balance is not None
    assert not rig.service.controller.balance.tripped
    assert rig.service.health()[0] == HealthStatus.OK


def test_a_motion_command_alone_never_walks_a_gait_that_was_not_armed_by_a_stop() -> None:
    rig = Rig(ready=False)
    rig.tick(50, vx_mps=0.2)
    assert not rig.service.controller.walking and not rig.service.armed
    rig.bridge(SafetyLayer.NONE)  # the bridge follows, but no stop came since
    rig.tick(50, vx_mps=0.2)
    assert not rig.service.controller.walking and rig.service.ignored_disarmed == 100
    rig.tick(stop=True)
    assert rig.service.armed
    rig.tick(50, vx_mps=0.2)
    assert rig.service.controller.walking


def test_after_an_estop_and_its_reset_the_gait_needs_a_fresh_stop_before_walking() -> None:
    rig = Rig()
    rig.tick(100, vx_mps=0.2)
    assert rig.service.controller.walking
    rig.bridge(SafetyLayer.ESTOP)
    rig.tick(200, vx_mps=0.2)  # the operator's hand is still open: commands keep coming
    assert not rig.service.armed and not rig.service.controller.walking
    np.testing.assert_allclose(rig.tick().positions_rad, standing_angles(), atol=0.02)
    rig.bridge(SafetyLayer.TORQUE_OFF, torque=False)  # reset
    rig.tick(10, vx_mps=0.2)
    rig.bridge(SafetyLayer.STARTUP_RAMP)
    rig.tick(10, vx_mps=0.2)
    rig.bridge(SafetyLayer.NONE)  # ready again
    rig.tick(100, vx_mps=0.2)
    assert not rig.service.controller.walking, "a reset alone never restarts the walk"
    rig.tick(stop=True)
    rig.tick(50, vx_mps=0.2)
    assert rig.service.controller.walking


def test_a_watchdog_hold_does_not_disarm_but_a_sit_or_another_commander_does() -> None:
    rig = Rig()
    rig.tick(20, vx_mps=0.2)
    rig.bridge(SafetyLayer.WATCHDOG_HOLD)
    rig.tick(5, vx_mps=0.2)
    assert rig.service.armed
    rig.bridge(SafetyLayer.NONE, holder="gait-other")
    rig.tick()
    assert not rig.service.armed
    rig = Rig()
    rig.bridge(SafetyLayer.WATCHDOG_SIT)
    rig.tick()
    assert not rig.service.armed and "watchdog_sit" in rig.service.health()[1]


def test_a_started_gait_stands_up_from_the_measured_joints_not_the_stance() -> None:
    sitting = standing_angles() + np.tile([0.0, 0.5, -0.9], 4)
    rig = Rig(ready=False, stand_up_s=1.0)
    rig.joints(sitting)
    first = np.array(rig.tick().positions_rad)
    np.testing.assert_allclose(first, sitting, atol=0.01)
    seen = [np.array(rig.tick().positions_rad) for _ in range(120)]
    np.testing.assert_allclose(seen[-1], standing_angles(), atol=1e-6)
    assert np.abs(np.diff(np.array([first, *seen]), axis=0)).max() < 0.04


def test_with_no_measured_joints_the_gait_waits_then_stands_from_the_stance() -> None:
    bus = MemoryBus()
    service = GaitService(bus, GaitSettings(joint_state_wait_ms=200.0))
    for i in range(30):
        service.tick(T0 + i * TICK_NS)
    out = bus.messages(keys.JOINT_TARGETS)
    assert 8 <= len(out) <= 11  # nothing for the first 200 ms
    np.testing.assert_allclose(out[0].positions_rad, standing_angles(), atol=1e-9)


def test_a_frozen_loop_disarms_and_stands_up_again_from_the_measured_joints() -> None:
    rig = Rig()
    rig.tick(100, vx_mps=0.3, ttl_ms=2000)
    assert rig.service.controller.walking
    rig.now += 2_200_000_000  # SIGSTOP for 2.2 s, then SIGCONT
    slumped = standing_angles() + np.tile([0.0, 0.3, -0.5], 4)
    rig.joints(slumped)
    after = np.array(rig.tick(vx_mps=0.3, ttl_ms=2000).positions_rad)
    assert not rig.service.armed and "stalled" in rig.service.disarmed_because
    np.testing.assert_allclose(after, slumped, atol=0.01)
    rig.tick(300, vx_mps=0.3, ttl_ms=2000)
    assert not rig.service.controller.walking, "it never resumes walking on its own"


def test_a_second_sender_cannot_take_over_while_the_command_in_force_lasts() -> None:
    rig = Rig()
    for _ in range(200):
        rig.command(vx_mps=0.2)
        for _ in range(50):
            rig.command(source="intruder", vx_mps=-0.3, yaw_rate_rps=1.0)
        rig.tick()
    assert rig.service.controller.gait.velocity[0] > 0.15
    assert abs(rig.service.controller.gait.velocity[2]) < 1e-9
    assert rig.service.lease_refused >= 190  # one refusal per tick: a slot per sender


def test_a_command_stamped_in_the_future_is_refused_and_cannot_lock_out_the_operator() -> None:
    rig = Rig()
    rig.tick(20, vx_mps=0.0, stop=True)
    rig.command(stamp_ns=rig.now + 3_600_000_000_000, vx_mps=0.3)  # an hour ahead
    rig.tick()
    rig.tick(100, stop=True)
    assert not rig.service.controller.walking
    assert rig.service.refused == 1
    rig.tick(50, vx_mps=0.2)
    assert rig.service.controller.walking, "the operator's commands still count"


def test_targets_say_whether_the_gait_is_armed() -> None:
    rig = Rig(ready=False)
    assert rig.tick().armed is False
    rig.bridge(SafetyLayer.NONE)
    rig.tick(stop=True)
    assert rig.tick().armed is True


def test_targets_say_which_camera_source_the_command_came_from() -> None:
    rig = Rig()
    assert rig.tick().input_source is InputSource.NONE
    out = rig.tick(vx_mps=0.1, input_source=InputSource.SYNTHETIC)
    assert out.input_source is InputSource.SYNTHETIC


# --- live settings: a set between two ticks changes the walk from the next step -------


def set_param(rig: Rig, name: str, value: object) -> ParamReply:
    """What the runner does with a set from the bus: queue it, apply it at the tick boundary."""
    return apply_set(ParamServer(rig.service), name, value)


def test_a_lower_speed_limit_slows_the_walk_in_progress() -> None:
    rig = Rig()
    rig.tick(100, vx_mps=0.3)
    c = rig.service.controller
    assert c.gait.velocity[0] > 0.29
    reply = set_param(rig, "max_vx_mps", 0.1)
    assert reply.ok and reply.values_json == {"max_vx_mps": "0.1"}
    (notice,) = rig.bus.messages(keys.PARAMS_CHANGED)  # announced, with every setting
    assert notice.service == "gait" and notice.values_json["max_vx_mps"] == "0.1"
    phase = c.gait.phase
    rig.tick(1, vx_mps=0.3)
    assert c.walking and abs(c.gait.phase - phase) < 0.05  # walks on: no stand-up
    assert c.gait.velocity[0] > 0.29 - 0.6 * 0.011  # slowing at the gait's deceleration
    rig.tick(100, vx_mps=0.3)
    assert c.gait.velocity[0] == 0.1 and rig.service.settings.max_vx_mps == 0.1


def test_the_trot_timing_is_read_at_start_only() -> None:
    rig = Rig()
    reply = set_param(rig, "period_s", 0.5)
    assert not reply.ok and "read at start only" in reply.error
    assert rig.service.controller.gait.params.period_s == 0.36
    assert not rig.bus.messages(keys.PARAMS_CHANGED)
