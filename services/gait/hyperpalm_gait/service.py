"""The gait service: latest body command in, 12 joint targets out, at a fixed 100 Hz."""

from __future__ import annotations

import os
import re
import socket

import numpy as np

from hyperpalm_gait.balance import Balance, Measured, measured_from
from hyperpalm_gait.controller import GaitController
from hyperpalm_gait.gait import GaitParams
from hyperpalm_gait.settings import GaitSettings
from hyperpalm_runtime.bus import Bus
from hyperpalm_runtime.service import Service, run_service
from hyperpalm_runtime.settings import RuntimeSettings
from hyperpalm_schemas import BodyCommand, HealthStatus, JointTargets, SafetyLayer, keys


def default_commander() -> str:
    """A stable id for this gait process: gait-<host>-<pid>."""
    host = re.sub(r"[^A-Za-z0-9_.-]", "-", socket.gethostname())[:40]
    return f"gait-{host}-{os.getpid()}"


def params_from(settings: GaitSettings) -> GaitParams:
    return GaitParams(
        period_s=settings.period_s,
        duty=settings.duty,
        step_height_m=settings.step_height_m,
        max_vx_mps=settings.max_vx_mps,
        max_vy_mps=settings.max_vy_mps,
        max_yaw_rate_rps=settings.max_yaw_rate_rps,
        accel_mps2=settings.accel_mps2,
        yaw_accel_rps2=settings.yaw_accel_rps2,
    )


FOLLOWING_LAYERS = (SafetyLayer.NONE, SafetyLayer.CLAMP, SafetyLayer.RATE_LIMIT)
"""Bridge safety layers under which the servos still track the gait's targets."""

REALTIME_PRIORITY = 20
"""SCHED_FIFO priority asked for where permitted, above the servo bridge (12): the trot loop is
the one with a jitter budget, and its tick is the shorter."""


class GaitService(Service):
    """Trot and body pose from BODY_COMMAND; an expired command slows the robot to a stand."""

    name = "gait"
    rate_hz = 100.0
    tick_on_input = True  # a new command is obeyed at once, not at the next 10 ms tick

    def __init__(self, bus: Bus, settings: GaitSettings | None = None) -> None:
        super().__init__(bus)
        self.settings = settings or GaitSettings()
        self.commander = self.settings.commander or default_commander()
        self.controller = GaitController(
            params_from(self.settings),
            pose_rate_mps=self.settings.pose_rate_mps,
            pose_rate_rps=self.settings.pose_rate_rps,
            walk_reach_m=self.settings.walk_reach_m,
            speed_fraction=self.settings.joint_speed_fraction,
            walk_tilt_rad=self.settings.walk_tilt_rad,
            balance=Balance() if self.settings.balance else None,
        )
        self._commands = bus.latest(keys.BODY_COMMAND)
        # Read on the scheduled ticks only: the bridge's 100 Hz states must not wake the loop.
        self._body_states = bus.latest(keys.BODY_STATE, wake=False)
        self._body: Measured | None = None
        self._safety = bus.events(keys.SAFETY_STATE, wake=False)
        self._legs_follow = True
        """Whether the bridge last said it follows this gait (torque on, no e-stop, watchdog,
        ramp or other commander); True until it says anything."""
        self._command: BodyCommand | None = None
        self._expires_ns = 0
        self._last_ns: int | None = None
        self._held_pose = np.zeros(6)
        self._last_stamp: dict[str, int] = {}
        self.expired = 0
        """How many times a command ran out without a successor."""
        self.refused = 0
        """Commands ignored as stale, replayed or out of order."""

    def _fresh(self, cmd: BodyCommand, now_ns: int) -> bool:
        """Whether a command is newer than the last one from its sender, and not too old."""
        stamp, source = cmd.header.stamp_ns, cmd.header.source
        max_age_ns = self.settings.max_command_age_ms * 1e6
        if (max_age_ns and now_ns - stamp > max_age_ns) or stamp <= self._last_stamp.get(
            source, -1
        ):
            self.refused += 1
            return False
        self._last_stamp[source] = stamp
        return True

    def wants_early_tick(self) -> bool:
        """A command from a new camera frame, or a stop, is obeyed at once; modes' 50 Hz
        repeats of the command in force wait for the scheduled tick."""
        new = self._commands.waiting()
        if new is None:
            return False
        held = self._command
        return held is None or new.stop or new.header.origin_stamp_ns != held.header.origin_stamp_ns

    def _targets(self, now_ns: int) -> tuple[np.ndarray, np.ndarray, int]:
        """Velocity, pose and origin stamp to steer by right now."""
        new = self._commands.take()
        if new is not None and self._fresh(new, now_ns):
            # The TTL runs from receipt, so clock skew between machines cannot expire it early.
            self._command, self._expires_ns = new, now_ns + new.ttl_ms * 1_000_000
        cmd = self._command
        if cmd is None:
            return np.zeros(3), self._held_pose, 0
        if now_ns > self._expires_ns:
            self.expired += 1
            self._command = None
            if self.settings.on_expiry == "neutral":
                self._held_pose = np.zeros(6)
            return np.zeros(3), self._held_pose, 0
        pose = np.array([cmd.x_m, cmd.y_m, cmd.z_m, cmd.roll_rad, cmd.pitch_rad, cmd.yaw_rad])
        self._held_pose = pose
        if cmd.stop:
            return np.zeros(3), pose, cmd.header.origin_stamp_ns
        velocity = np.array([cmd.vx_mps, cmd.vy_mps, cmd.yaw_rate_rps])
        return velocity, pose, cmd.header.origin_stamp_ns

    def _measured(self, now_ns: int) -> Measured | None:
        """The newest body state while it is fresh, for the balance feedback."""
        state = self._body_states.take()
        if state is not None and not state.fallen:
            velocity = state.velocity_mps if state.velocity_measured else None
            self._body = measured_from(state.euler_deg, velocity, state.header.stamp_ns)
        elif state is not None:
            self._body = None  # fallen: no correction can help, and it would thrash the legs
        body = self._body
        max_age_ns = self.settings.body_state_max_age_ms * 1e6
        if body is None or abs(now_ns - body.stamp_ns) > max_age_ns:
            return None
        return body

    def tick(self, now_ns: int) -> None:
        period = 1.0 / float(self.rate_hz or 100.0)
        dt = period if self._last_ns is None else (now_ns - self._last_ns) / 1e9
        self._last_ns = now_ns
        # A stalled loop must not make the feet jump: never integrate more than 3 periods.
        dt = float(np.clip(dt, 0.0, 3 * period))
        velocity, pose, origin = self._targets(now_ns)
        for state in self._safety.drain():
            self._legs_follow = (
                state.torque_enabled
                and not state.estopped
                and state.layer in FOLLOWING_LAYERS
                and state.lease_holder == self.commander
            )
        q = self.controller.step(dt, velocity, pose, self._measured(now_ns), self._legs_follow)
        self.bus.publish(
            keys.JOINT_TARGETS,
            JointTargets(
                header=self.header(origin),
                positions_rad=[float(v) for v in q],
                commander=self.commander,
            ),
        )

    def health(self) -> tuple[HealthStatus, str]:
        c = self.controller
        detail = (
            f"walking={c.walking} unreachable_ticks={c.unreachable} expired={self.expired}"
            f" speed_limited_ticks={c.speed_limited} lowered_ticks={c.lowered}"
            f" balanced_ticks={c.balanced} slowed_ticks={c.slowed}"
        )
        if c.balance is not None and c.balance.tripped:
            return (
                HealthStatus.DEGRADED,
                "balance off: the tilt correction stayed at its cap for 1 s (check the body "
                f"state's signs, e.g. the IMU placement); {detail}",
            )
        return HealthStatus.OK, detail


def main() -> None:
    run_service(lambda bus: GaitService(bus, GaitSettings()), RuntimeSettings(), REALTIME_PRIORITY)
