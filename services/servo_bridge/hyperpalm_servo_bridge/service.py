"""The servo bridge service: joint targets in, through the safety chain, out to the driver."""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import ClassVar

import numpy as np

from hyperpalm_runtime.bus import Bus
from hyperpalm_runtime.placement import Core
from hyperpalm_runtime.service import Service, run_service
from hyperpalm_runtime.settings import HyperpalmSettings
from hyperpalm_schemas import (
    BodyState,
    ClockReply,
    ColorFrame,
    HealthStatus,
    JointStates,
    SafetyLayer,
    SafetyState,
    keys,
)
from hyperpalm_schemas.rotations import quat_to_rpy
from hyperpalm_servo_bridge.drivers.base import BodyReading, ServoDriver
from hyperpalm_servo_bridge.factory import build_driver, safety_config
from hyperpalm_servo_bridge.imu import BNO055, open_bno055
from hyperpalm_servo_bridge.jpeg import jpeg_size
from hyperpalm_servo_bridge.limits import robot_limits
from hyperpalm_servo_bridge.safety import Command, SafetyChain
from hyperpalm_servo_bridge.settings import ServoBridgeSettings

log = logging.getLogger("hyperpalm.servo_bridge")
REALTIME_PRIORITY = 12
"""SCHED_FIFO priority asked for where permitted, every thread; the sim's renderer is a child
process and stays ordinary (nice 10)."""
TIGHTER_IS_LOWER = ("max_speed_rps", "watchdog_hold_ms", "watchdog_sit_ms", "max_target_age_ms")
"""The safety limits that may change while running, and only downwards (0 turns the target age
check off, so it counts as the loosest)."""


def _finite_list(a: np.ndarray) -> list[float]:
    """``np.nan_to_num(a).tolist()``, without nan_to_num's cost (~25 µs) when all is finite."""
    return (a if np.isfinite(a).all() else np.nan_to_num(a)).tolist()


class ServoBridgeService(Service):
    """Runs the safety chain at 100 Hz (the gait's rate) and owns the servo driver."""

    name = "servo_bridge"
    rate_hz = 100.0
    tick_on_input = True  # an e-stop, or targets from a new frame, act at once
    live_settings: ClassVar[tuple[str, ...]] = TIGHTER_IS_LOWER

    def __init__(
        self,
        bus: Bus,
        settings: ServoBridgeSettings,
        driver: ServoDriver | None = None,
        imu: BNO055 | None = None,
    ) -> None:
        super().__init__(bus)
        self.settings = settings
        if imu is None and settings.imu == "bno055":
            imu = open_bno055(settings.imu_i2c_bus, settings.imu_address, settings.imu_placement)
        self.imu = imu
        """Orientation source when the driver measures no body pose (hardware drivers)."""
        self.imu_faults = 0
        self.chain = SafetyChain(safety_config(settings, robot_limits()))
        self.driver = driver if driver is not None else build_driver(settings)
        self.driver.open()
        self.driver.set_torque(False)
        self.torque_on = False
        # A slot per commander: a flood from one sender cannot starve the lease holder's stream.
        self.targets = bus.latest_by_source(keys.JOINT_TARGETS, lambda m: m.commander)
        self.estops = bus.events(keys.ESTOP)
        self.resets = bus.events(keys.ESTOP_RESET)
        self.fault_total = 0
        self._tick_failed = ""
        """Which driver call failed this tick ('' for none)."""
        self._last_fault = ""
        self._origin_ns = 0
        self._last_q: np.ndarray | None = None
        self._last_q_t = 0.0
        self._published_state: tuple[object, ...] | None = None
        self._next_state = 0.0
        self._next_camera = 0.0
        self._next_torque_off = 0.0
        # Replies come from a Zenoh thread; a header is safe to make there (atomic seq).
        bus.declare_queryable(
            keys.clock_query_key(bus.robot), lambda: ClockReply(header=self.header())
        )

    def refuse_settings(self, old: HyperpalmSettings, new: HyperpalmSettings) -> str:
        """Safety limits only tighten at run time: loosening one needs a restart with a new
        config, where it is in plain sight."""
        assert isinstance(old, ServoBridgeSettings) and isinstance(new, ServoBridgeSettings)
        for name in TIGHTER_IS_LOWER:
            a, b = getattr(old, name), getattr(new, name)
            off_is_loosest = name == "max_target_age_ms"  # 0 turns that check off
            if (a != 0 and (b == 0 or b > a)) if off_is_loosest else b > a:
                return (
                    f"{name} may only tighten while running ({b} is looser than {a}); "
                    "loosen it with a new config and a restart"
                )
        if new.watchdog_sit_ms < new.watchdog_hold_ms:
            return "watchdog_sit_ms must not be shorter than watchdog_hold_ms"
        return ""

    def apply_settings(self, new: HyperpalmSettings) -> None:
        """The safety chain takes the tighter limits from this tick on."""
        assert isinstance(new, ServoBridgeSettings)
        self.settings = new
        self.chain.cfg = safety_config(new, robot_limits())

    def wants_early_tick(self) -> bool:
        """E-stops and resets at once; joint targets only when they carry a new camera frame
        (the gait's 100 Hz stream otherwise lands on the bridge's own 100 Hz ticks)."""
        if len(self.estops) or len(self.resets):
            return True
        return any(
            m.header.origin_stamp_ns not in (0, self._origin_ns) for m in self.targets.waiting()
        )

    def tick(self, now_ns: int) -> None:
        now = now_ns / 1e9
        # Resets before e-stops, so an e-stop arriving in the same tick always wins.
        for reset in self.resets.drain():
            if self.chain.reset(now, reset.confirm, reset.latch_id, reset.reason):
                log.warning("e-stop reset by %s: %s", reset.header.source, reset.reason)
            elif self.chain.estopped:
                log.warning("e-stop reset from %s refused", reset.header.source)
        for stop in self.estops.drain():
            if not self.chain.estopped:
                log.warning("E-STOP from %s: %s", stop.header.source, stop.reason)
            self.chain.estop(now, f"{stop.header.source}: {stop.reason}")
        msg = self.chain.offer_latest(now, self.targets.take_all())
        self.targets.pin(self.chain.lease_holder)
        if msg is not None:
            self._origin_ns = msg.header.origin_stamp_ns
        measured = self._guard(self.driver.read_positions, "read")
        cmd = self.chain.step(now, measured)
        self._apply(now, cmd)
        if self.chain.driver_tick(now, self._tick_failed):
            self._apply(now, Command(False, None))
        self._tick_failed = ""
        self._publish_joints(now, measured, cmd)
        self._publish_safety(now)
        self._publish_body()
        self._publish_camera(now)

    def _call(self, call: Callable[..., object], what: str, *args: object) -> tuple[bool, object]:
        """Run a driver call: (True, its result), or (False, None) with this tick marked failed."""
        try:
            return True, call(*args)
        except Exception as exc:
            self.fault_total += 1
            self._tick_failed = self._last_fault = f"{what}: {exc}"[:150]
            faults = self.chain.driver_faults
            if faults < 3 or faults % 100 == 0:
                log.error("driver %s failed (%d ticks in a row): %s", what, faults + 1, exc)
            return False, None

    def _guard(self, call: Callable[..., object], what: str, *args: object) -> np.ndarray | None:
        """A driver call whose array result (or None on failure) is all that matters."""
        result = self._call(call, what, *args)[1]
        return result if isinstance(result, np.ndarray) else None

    def _apply(self, now: float, cmd: Command) -> None:
        if cmd.enable and cmd.positions is not None:
            # The goal register first, so enabling torque cannot jump to a stale goal; if
            # either call fails, torque goes (back) off and the chain starts over.
            ok = self._call(self.driver.write_positions, "goal before torque on", cmd.positions)[0]
            ok = ok and self._call(self.driver.set_torque, "torque on", True)[0]
            self.chain.torque_result(now, ok, self._last_fault)
            self.torque_on = ok
            if not ok:
                self._call(self.driver.set_torque, "torque off", False)
                self._next_torque_off = now + self.settings.safety_period_s
        elif cmd.torque and cmd.positions is not None:
            self._guard(self.driver.write_positions, "write", cmd.positions)
        elif self.torque_on or now >= self._next_torque_off:
            # Broadcast torque-off has no reply, so repeat it while torque should be off.
            self._guard(self.driver.set_torque, "torque off", False)
            self.torque_on = False
            self._next_torque_off = now + self.settings.safety_period_s

    def _publish_joints(self, now: float, measured: np.ndarray | None, cmd: Command) -> None:
        q = measured if measured is not None else cmd.positions
        if q is None:
            q = self._last_q
        if q is None or not np.isfinite(q).all():
            return
        vel = self.driver.read_velocities()
        if vel is None:
            dt = now - self._last_q_t
            vel = (q - self._last_q) / dt if self._last_q is not None and dt > 0 else np.zeros(12)
        eff = self.driver.read_efforts()
        self._last_q, self._last_q_t = q.copy(), now
        self.bus.publish(
            keys.JOINT_STATES,
            JointStates(
                header=self.header(self._origin_ns),
                positions_rad=np.minimum(np.maximum(q, -6.3), 6.3).tolist(),
                velocities_rps=_finite_list(vel),
                efforts_nm=[0.0] * 12 if eff is None else _finite_list(eff),
                torque_enabled=self.torque_on,
            ),
        )

    def _publish_safety(self, now: float) -> None:
        layer, reason = self.chain.layer(now)
        c = self.chain.counters
        chain = self.chain
        state = (
            layer,
            chain.estopped,
            self.torque_on,
            chain.lease_holder,
            chain.latch_id,
            chain.commander_armed,
        )
        if state == self._published_state and now < self._next_state:
            return
        self._published_state, self._next_state = state, now + self.settings.safety_period_s
        self.bus.publish(
            keys.SAFETY_STATE,
            SafetyState(
                header=self.header(),
                estopped=self.chain.estopped,
                torque_enabled=self.torque_on,
                layer=layer,
                reason=reason[:200],
                lease_holder=self.chain.lease_holder,
                rejected=c.rejected + c.lease_refused,
                clamped=c.clamped,
                latch_id=self.chain.latch_id,
                commander_armed=self.chain.commander_armed,
            ),
        )

    def _publish_body(self) -> None:
        """The driver's body pose, or else the IMU's orientation alone (position and velocity
        then published as not measured)."""
        body: BodyReading | None = self.driver.body()
        measured = body is not None
        if body is None:
            q = self._read_imu()
            if q is None:
                return
            body = BodyReading((0.0, 0.0, 0.0), q, (0.0, 0.0, 0.0))
        roll, pitch, yaw = (float(a) for a in np.degrees(quat_to_rpy(body.quaternion_wxyz)))
        self.bus.publish(
            keys.BODY_STATE,
            BodyState(
                header=self.header(),
                position_m=body.position_m,
                quaternion_wxyz=body.quaternion_wxyz,
                euler_deg=(roll, pitch, yaw),
                velocity_mps=body.velocity_mps,
                fallen=abs(roll) > 60.0 or abs(pitch) > 60.0,
                position_measured=measured,
                velocity_measured=measured,
            ),
        )

    def _read_imu(self) -> tuple[float, float, float, float] | None:
        """The IMU's orientation, if there is an IMU and it answers."""
        if self.imu is None:
            return None
        try:
            return self.imu.quaternion()
        except OSError as exc:  # the gait runs open loop without it; the servos are fine
            self.imu_faults += 1
            if self.imu_faults < 3 or self.imu_faults % 1000 == 0:
                log.warning("IMU read failed (%d so far): %s", self.imu_faults, exc)
            return None

    def _publish_camera(self, now: float) -> None:
        if self.settings.camera_hz <= 0 or now < self._next_camera:
            return
        self._next_camera = now + 1.0 / self.settings.camera_hz
        jpeg = self.driver.camera_jpeg()
        size = jpeg_size(jpeg) if jpeg else None
        if jpeg is None or size is None:
            return
        self.bus.publish(
            keys.ROBOT_CAMERA,
            ColorFrame(
                header=self.header(),
                camera="robot",
                encoding="jpeg",
                width=size[0],
                height=size[1],
                jpeg=np.frombuffer(jpeg, dtype=np.uint8),
            ),
        )

    def health(self) -> tuple[HealthStatus, str]:
        layer, reason = self.chain.layer(self.chain.last_step_s)
        faults = self.chain.driver_faults
        if faults:
            return HealthStatus.ERROR, f"driver failing ({faults} ticks): {self._last_fault}"
        if self.chain.estopped:
            return HealthStatus.DEGRADED, reason
        detail = f"{layer.value}: {reason}" if layer != SafetyLayer.NONE else reason
        imu = f"; imu faults {self.imu_faults}" if self.imu is not None else ""
        return (
            HealthStatus.OK,
            f"{self.driver.name}; {detail}; driver faults {self.fault_total}{imu}",
        )

    def child_pids(self) -> list[int]:
        return self.driver.child_pids()

    def close(self) -> None:
        try:
            self.driver.set_torque(False)
        except Exception as exc:
            log.error("torque off at shutdown failed: %s", exc)
        self.driver.close()
        if self.imu is not None:
            self.imu.close()


def main() -> None:
    run_service(
        lambda bus: ServoBridgeService(bus, ServoBridgeSettings()),
        realtime_priority=REALTIME_PRIORITY,
        core=Core.PATH,
    )
