"""The service on a MemoryBus with scripted messages: what reaches the driver and the bus."""

from __future__ import annotations

import time

import numpy as np
import pytest

from hyperpalm_runtime.bus import MemoryBus
from hyperpalm_schemas import (
    ClockReply,
    EStop,
    EStopReset,
    Header,
    JointTargets,
    SafetyLayer,
    keys,
)
from hyperpalm_servo_bridge.drivers.base import BodyReading, create, names
from hyperpalm_servo_bridge.drivers.dry_run import DryRunDriver
from hyperpalm_servo_bridge.jpeg import jpeg_size
from hyperpalm_servo_bridge.limits import sit_pose, stand_pose
from hyperpalm_servo_bridge.service import ServoBridgeService
from hyperpalm_servo_bridge.settings import ServoBridgeSettings

T0_NS = 1_700_000_000_000_000_000
TICK_NS = 10_000_000
STAND, SIT = stand_pose(), sit_pose()
# Just enough JPEG for the size parser: SOI, an SOF0 segment for 16x8, EOI.
JPEG = bytes.fromhex("ffd8 ffc0 0011 08 0008 0010 03 012200 021101 031101 ffd9")


class Rig:
    def __init__(self, driver: DryRunDriver | None = None, **settings: object) -> None:
        self.bus = MemoryBus()
        self.driver = driver or DryRunDriver(initial_rad=SIT)
        self.svc = ServoBridgeService(
            self.bus, ServoBridgeSettings(startup_ramp_s=0.5, **settings), driver=self.driver
        )
        self.now, self.seq = T0_NS, 0

    def header(self, source: str = "test") -> Header:
        self.seq += 1
        return Header(source=source, seq=self.seq, stamp_ns=self.now)

    def target(self, q: np.ndarray, commander: str = "gait") -> None:
        self.bus.publish(
            keys.JOINT_TARGETS,
            JointTargets(header=self.header(), positions_rad=list(q), commander=commander),
        )

    def run(self, ticks: int, q: np.ndarray | None = None) -> None:
        for _ in range(ticks):
            if q is not None:
                self.target(q)
            self.svc.tick(self.now)
            self.now += TICK_NS


def test_registry_knows_every_driver_and_imports_lazily() -> None:
    assert {"dry-run", "sim", "pca9685", "feetech", "dynamixel"} <= set(names())
    assert isinstance(create("dry-run"), DryRunDriver)
    with pytest.raises(KeyError):
        create("no-such-driver")


def test_follows_targets_after_a_ramp_and_publishes_states() -> None:
    rig = Rig()
    rig.run(5)
    assert not rig.driver.torque and rig.driver.writes == 0
    rig.run(120, STAND)
    assert rig.driver.torque
    np.testing.assert_allclose(rig.driver.positions, STAND, atol=1e-9)
    torque_on, first = rig.driver.history[0]
    assert not torque_on  # the goal is written before torque comes on...
    np.testing.assert_allclose(first, SIT)  # ...and it is where the legs already are
    states = rig.bus.messages(keys.JOINT_STATES)
    assert states[-1].torque_enabled
    np.testing.assert_allclose(states[-1].positions_rad, STAND, atol=1e-9)
    layers = [s.layer for s in rig.bus.messages(keys.SAFETY_STATE)]
    assert SafetyLayer.STARTUP_RAMP in layers and layers[-1] == SafetyLayer.NONE
    assert rig.bus.messages(keys.SAFETY_STATE)[-1].lease_holder == "gait"


def test_estop_from_anyone_latches_and_needs_confirmed_reset() -> None:
    rig = Rig()
    rig.run(80, STAND)
    rig.bus.publish(keys.ESTOP, EStop(header=rig.header("console"), reason="test"))
    writes = rig.driver.writes
    rig.run(30, STAND)
    assert not rig.driver.torque and rig.driver.writes == writes
    last = rig.bus.messages(keys.SAFETY_STATE)[-1]
    assert last.estopped and last.layer == SafetyLayer.ESTOP and "console" in last.reason
    latch = last.latch_id
    rig.bus.publish(
        keys.ESTOP_RESET, EStopReset(header=rig.header(), confirm=False, latch_id=latch)
    )
    rig.run(10, STAND)
    assert rig.bus.messages(keys.SAFETY_STATE)[-1].estopped
    # a reset and a new e-stop in the same tick: the e-stop wins
    rig.bus.publish(keys.ESTOP_RESET, EStopReset(header=rig.header(), confirm=True, latch_id=latch))
    rig.bus.publish(keys.ESTOP, EStop(header=rig.header("pendant")))
    rig.run(5, STAND)
    assert rig.bus.messages(keys.SAFETY_STATE)[-1].estopped
    reset = EStopReset(header=rig.header(), confirm=True, latch_id=rig.svc.chain.latch_id)
    rig.bus.publish(keys.ESTOP_RESET, reset)
    rig.run(1)
    assert not rig.bus.messages(keys.SAFETY_STATE)[-1].estopped
    rig.run(5, STAND)
    assert rig.driver.torque


def test_watchdog_sits_and_releases_torque_when_targets_stop() -> None:
    rig = Rig(watchdog_hold_ms=100, watchdog_sit_ms=1000, sit_speed_rps=1.0, sit_settle_ms=100)
    rig.run(80, STAND)
    rig.run(400)
    assert not rig.driver.torque
    np.testing.assert_allclose(rig.driver.positions, SIT, atol=1e-9)
    firsts: dict[SafetyLayer, int] = {}
    for s in rig.bus.messages(keys.SAFETY_STATE):
        firsts.setdefault(s.layer, s.header.seq)
    assert firsts.keys() >= {SafetyLayer.WATCHDOG_HOLD, SafetyLayer.WATCHDOG_SIT}


def test_persistent_driver_faults_latch_the_estop() -> None:
    class Flaky(DryRunDriver):
        fail = False

        def read_positions(self) -> np.ndarray | None:
            if self.fail:
                raise OSError("bus unplugged")
            return super().read_positions()

    driver = Flaky(initial_rad=SIT)
    rig = Rig(driver=driver, max_bus_faults=5)
    rig.run(60, STAND)
    driver.fail = True
    rig.run(4, STAND)
    assert not rig.bus.messages(keys.SAFETY_STATE)[-1].estopped
    rig.run(1, STAND)
    rig.run(1, STAND)
    state = rig.bus.messages(keys.SAFETY_STATE)[-1]
    assert state.estopped and "bus unplugged" in state.reason
    assert not driver.torque


def test_body_and_camera_are_published_when_the_driver_has_them() -> None:
    class WithBody(DryRunDriver):
        def body(self) -> BodyReading | None:
            return BodyReading((0.0, 0.0, 0.2), (0.9659258, 0.2588190, 0.0, 0.0), (0.1, 0.0, 0.0))

        def camera_jpeg(self) -> bytes | None:
            return JPEG

    rig = Rig(driver=WithBody(initial_rad=SIT), camera_hz=10.0)
    rig.run(30)
    body = rig.bus.messages(keys.BODY_STATE)[-1]
    assert body.euler_deg[0] == pytest.approx(30.0, abs=1e-3) and not body.fallen
    frames = rig.bus.messages(keys.ROBOT_CAMERA)
    assert 3 <= len(frames) <= 4  # 10 Hz over 0.3 s
    assert (frames[-1].encoding, frames[-1].width, frames[-1].height) == ("jpeg", 16, 8)
    assert frames[-1].jpeg is not None and bytes(frames[-1].jpeg) == JPEG


def test_jpeg_size_refuses_garbage() -> None:
    assert jpeg_size(JPEG) == (16, 8)
    assert jpeg_size(b"not a jpeg") is None
    assert jpeg_size(JPEG[:6]) is None


def test_estops_and_targets_from_a_new_frame_act_before_the_scheduled_tick() -> None:
    rig = Rig()
    assert not rig.svc.wants_early_tick()
    rig.target(STAND)  # origin 0: the gait's stance while nobody drives
    assert not rig.svc.wants_early_tick()
    rig.run(1)
    rig.bus.publish(
        keys.JOINT_TARGETS,
        JointTargets(
            header=Header(source="gait", seq=99, stamp_ns=rig.now, origin_stamp_ns=7),
            positions_rad=list(STAND),
            commander="gait",
        ),
    )
    assert rig.svc.wants_early_tick(), "targets carrying a new camera frame"
    rig.run(1)
    rig.bus.publish(keys.ESTOP, EStop(header=rig.header("console"), reason="now"))
    assert rig.svc.wants_early_tick(), "an e-stop never waits for the tick"


def test_a_goal_write_that_fails_before_torque_on_leaves_torque_off() -> None:
    class FailsFirstGoal(DryRunDriver):
        failures = 1

        def write_positions(self, positions_rad: np.ndarray) -> None:
            if not self.torque and self.failures:
                self.failures -= 1
                raise OSError("goal write timed out")
            super().write_positions(positions_rad)

    driver = FailsFirstGoal(initial_rad=SIT)
    rig = Rig(driver=driver)
    rig.run(1, STAND)
    assert not driver.torque and driver.history == []  # the failed write kept torque off
    assert rig.bus.messages(keys.SAFETY_STATE)[-1].torque_enabled is False
    rig.run(80, STAND)
    assert driver.torque
    # Torque came on right after a goal write that succeeded, holding the measured pose.
    first_on = next(i for i, (torque, _q) in enumerate(driver.history) if torque)
    assert first_on >= 1 and not driver.history[first_on - 1][0]
    np.testing.assert_allclose(driver.history[first_on - 1][1], SIT, atol=1e-9)


def test_a_flood_from_a_second_commander_never_takes_the_lease() -> None:
    rig = Rig()
    rig.run(80, STAND)
    for _ in range(300):
        rig.target(STAND)
        for _ in range(50):  # 5,000 messages a second against the gait's 100
            rig.target(STAND + 0.6, commander="intruder")
        rig.svc.tick(rig.now)
        rig.now += TICK_NS
    assert rig.svc.chain.lease_holder == "gait"
    np.testing.assert_allclose(rig.driver.positions, STAND, atol=1e-9)


def test_the_bridge_answers_clock_queries_with_its_own_clock() -> None:
    rig = Rig()
    before = time.time_ns()
    reply = rig.bus.query(keys.clock_query_key("hp1"), ClockReply)
    assert reply is not None and before <= reply.header.stamp_ns <= time.time_ns()
    assert reply.header.source == "servo_bridge"


def test_safety_state_says_whether_the_commander_obeys_motion() -> None:
    rig = Rig()
    rig.run(60, STAND)
    assert rig.bus.messages(keys.SAFETY_STATE)[-1].commander_armed is True
    header = rig.header()
    waiting = JointTargets(header=header, positions_rad=list(STAND), commander="gait", armed=False)
    rig.bus.publish(keys.JOINT_TARGETS, waiting)
    rig.run(1)
    assert rig.bus.messages(keys.SAFETY_STATE)[-1].commander_armed is False
