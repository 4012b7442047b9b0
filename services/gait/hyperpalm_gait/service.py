"""The gait service: latest body command in, 12 joint targets out, at a fixed 100 Hz.

It walks only while armed. It starts disarmed, and disarms whenever the servo bridge stops
following it (e-stop, torque off, watchdog sit, a ramp, another commander) or its own loop
stalls; it arms again on a stop command that arrives once the bridge is following it, so motion
always needs a fresh operator command after a restart or a reset. At start, and after a stall,
it stands up from the joints as measured.
"""

from __future__ import annotations

import logging
import os
import re
import socket
from typing import ClassVar

import numpy as np

from hyperpalm_gait.settings import GaitSettings
from hyperpalm_robot.balance import Balance, Measured, measured_from
from hyperpalm_robot.gait_tuning import GaitTuning
from hyperpalm_robot.small_arrays import clip_scalar
from hyperpalm_runtime.bus import Bus
from hyperpalm_runtime.placement import Core
from hyperpalm_runtime.service import Service, run_service
from hyperpalm_runtime.settings import HyperpalmSettings
from hyperpalm_schemas import (
    BodyCommand,
    HealthStatus,
    InputSource,
    JointStates,
    JointTargets,
    keys,
)

log = logging.getLogger("hyperpalm.gait")


def default_commander() -> str:
    """A stable id for this gait process: gait-<host>-<pid>."""
    host = re.sub(r"[^A-Za-z0-9_.-]", "-", socket.gethostname())[:40]
    return f"gait-{host}-{os.getpid()}"


def tuning_from(settings: GaitSettings) -> GaitTuning:
    """The controller's numbers from the settings (the same names)."""
    return GaitTuning.from_values(settings.model_dump())


LIVE_SETTINGS = (
    "max_vx_mps",
    "max_vy_mps",
    "max_yaw_rate_rps",
    "accel_mps2",
    "yaw_accel_rps2",
    "pose_rate_mps",
    "pose_rate_rps",
    "walk_tilt_rad",
)
"""What the operator may tune while it walks: the velocity envelope, the slews and the walking
tilt cap, which take effect from the next step with no jump. The trot's timing and step shape
(a foot in the air would jump), the walk reach, the joint speed cap and the balance need a
restart."""


REALTIME_PRIORITY = 20
"""SCHED_FIFO priority asked for where permitted, above the servo bridge (12): the trot loop is
the one with a jitter budget, and its tick is the shorter."""


class GaitService(Service):
    """Trot and body pose from BODY_COMMAND; an expired command slows the robot to a stand."""

    name = "gait"
    rate_hz = 100.0
    tick_on_input = True  # a new command is obeyed at once, not at the next 10 ms tick
    live_settings: ClassVar[tuple[str, ...]] = LIVE_SETTINGS

    def __init__(self, bus: Bus, settings: GaitSettings | None = None) -> None:
        super().__init__(bus)
        self.settings = settings or GaitSettings()
        self.commander = self.settings.commander or default_commander()
        self.controller = tuning_from(self.settings).controller(
            Balance() if self.settings.balance else None
        )
        # A slot per sender, so a flood from one cannot starve the commander in force.
        self._commands = bus.latest_by_source(keys.BODY_COMMAND)
        # Read on the scheduled ticks only: the bridge's 100 Hz states must not wake the loop.
        self._body_states = bus.latest(keys.BODY_STATE, wake=False)
        self._joint_states = bus.latest(keys.JOINT_STATES, wake=False)
        self._joints: JointStates | None = None
        self._body: Measured | None = None
        self._fallen = False
        self._safety = bus.events(keys.SAFETY_STATE, wake=False)
        self._legs_follow = False
        """Whether the bridge last said it follows this gait (torque on, no e-stop, watchdog,
        ramp or other commander)."""
        self._bridge_ready = False
        self.armed = False
        self.disarmed_because = "starting: waiting for the robot to be ready and a stop command"
        self._start_pending_ns: int | None = None
        """Since when the gait waits for measured joints to stand up from (None: not waiting)."""
        self._restart_q: np.ndarray | None = None
        self._holder = ""
        """The sender whose command is in force; others wait until it runs out."""
        self.lease_refused = 0
        self.ignored_disarmed = 0
        """Motion commands ignored while disarmed."""
        self._command: BodyCommand | None = None
        self._expires_ns = 0
        self._last_ns: int | None = None
        self._held_pose = np.zeros(6)
        self._last_stamp: dict[str, int] = {}
        self.expired = 0
        """How many times a command ran out without a successor."""
        self.refused = 0
        """Commands ignored as stale, replayed or out of order."""

    def apply_settings(self, new: HyperpalmSettings) -> None:
        """A live set, between two ticks: the walk goes on under the new limits and slews."""
        assert isinstance(new, GaitSettings)
        self.settings = new
        tuning_from(new).apply(self.controller)

    def _fresh(self, cmd: BodyCommand, now_ns: int) -> bool:
        """Whether a command is newer than the last one from its sender, and not too old."""
        stamp, source = cmd.header.stamp_ns, cmd.header.source
        max_age_ns = self.settings.max_command_age_ms * 1e6
        # A stamp from the future would outrank every honest command after it: refused, like
        # the bus does against the wall clock, here against the loop's own clock.
        ahead = self.bus.max_future_ns and stamp - now_ns > self.bus.max_future_ns
        if (
            ahead
            or (max_age_ns and now_ns - stamp > max_age_ns)
            or stamp <= self._last_stamp.get(source, -1)
        ):
            self.refused += 1
            return False
        self._last_stamp[source] = stamp
        return True

    def wants_early_tick(self) -> bool:
        """A command from a new camera frame, or a stop, is obeyed at once; modes' 50 Hz
        repeats of the command in force wait for the scheduled tick."""
        held = self._command
        return any(
            held is None or new.stop or new.header.origin_stamp_ns != held.header.origin_stamp_ns
            for new in self._commands.waiting()
        )

    def _disarm(self, why: str, now_ns: int, restart: bool = False) -> None:
        """Stop obeying motion until a fresh stop once the bridge follows; ``restart``: also
        stand up again from the measured joints (the loop was frozen)."""
        if self.armed or restart:
            log.warning("gait disarmed: %s", why)
        self.armed, self.disarmed_because = False, why
        self._command, self._held_pose = None, np.zeros(6)
        if restart:
            # Stand up from joints measured after the freeze, or else from the last targets,
            # which the bridge has been holding: never from joints measured before it.
            self._start_pending_ns, self._joints = now_ns, None
            self._restart_q = self.controller.last_targets

    def _observe_bridge(self, now_ns: int) -> None:
        for state in self._safety.drain():
            mine = state.lease_holder == self.commander
            self._legs_follow = state.following and mine
            # A watchdog hold is this gait's own hiccup (its targets came late): not a reason to
            # refuse the stop that arms it, or a loaded machine could keep it disarmed.
            self._bridge_ready = not state.interrupted and mine
            if state.interrupted or state.lease_holder not in ("", self.commander):
                why = f"servo bridge {state.layer.value}: {state.reason}"[:200]
                if self.armed:
                    self._disarm(why, now_ns)
                elif not self._bridge_ready:
                    self.disarmed_because = why

    def _accept(self, now_ns: int) -> BodyCommand | None:
        """The newest command of the sender in force; another sender's only once that one's
        command ran out (or there is none)."""
        latest = self._commands.take_all()
        in_force = self._command is not None and now_ns <= self._expires_ns
        mine = latest.pop(self._holder, None)
        others = sorted(latest.values(), key=lambda m: m.header.stamp_ns, reverse=True)
        if in_force and others:
            self.lease_refused += len(others)
            others = []
        for new in ([mine] if mine is not None else []) + others:
            if self._fresh(new, now_ns):
                self._holder = new.header.source
                # The TTL runs from receipt, so clock skew between machines cannot expire it
                # early.
                self._command, self._expires_ns = new, now_ns + new.ttl_ms * 1_000_000
                return new
        return None

    def _targets(self, now_ns: int) -> tuple[np.ndarray, np.ndarray, BodyCommand | None]:
        """Velocity, pose and the command in force to steer by right now."""
        new = self._accept(now_ns)
        if new is not None and not self.armed:
            if new.stop and self._bridge_ready and not self._fallen:
                self.armed, self.disarmed_because = True, ""
                log.info("gait armed by a stop from %s", new.header.source)
            else:
                self.ignored_disarmed += not new.stop
                self._command = None
        cmd = self._command
        if cmd is None:
            return np.zeros(3), self._held_pose, None
        if now_ns > self._expires_ns:
            self.expired += 1
            self._command = None
            if self.settings.on_expiry == "neutral":
                self._held_pose = np.zeros(6)
            return np.zeros(3), self._held_pose, None
        pose = np.array([cmd.x_m, cmd.y_m, cmd.z_m, cmd.roll_rad, cmd.pitch_rad, cmd.yaw_rad])
        self._held_pose = pose
        if cmd.stop:
            return np.zeros(3), pose, cmd
        return np.array([cmd.vx_mps, cmd.vy_mps, cmd.yaw_rate_rps]), pose, cmd

    def _ready_to_stand(self, now_ns: int) -> bool:
        """After a (re)start: stand up from the measured joints once they are known, or from
        the stance if none come (servos with no read-back publish none while torque is off)."""
        joints = self._joint_states.take()
        if joints is not None:
            self._joints = joints
        if self._start_pending_ns is None:
            return True
        waited_ms = (now_ns - self._start_pending_ns) / 1e6
        fallback = self._restart_q
        if (
            self._joints is None
            and fallback is None
            and waited_ms < self.settings.joint_state_wait_ms
        ):
            return False
        q = fallback if self._joints is None else np.array(self._joints.positions_rad)
        self.controller.begin_stand(q, self.settings.stand_up_s)
        self._start_pending_ns, self._restart_q = None, None
        return True

    def _measured(self, now_ns: int) -> Measured | None:
        """The newest body state while it is fresh, for the balance feedback."""
        state = self._body_states.take()
        if state is not None:
            self._fallen = state.fallen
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
        if self._last_ns is None:
            self._start_pending_ns = now_ns
        elif now_ns - self._last_ns > self.settings.stall_ms * 1e6:
            late_ms = (now_ns - self._last_ns) / 1e6
            self._disarm(f"the loop stalled for {late_ms:.0f} ms", now_ns, restart=True)
        dt = period if self._last_ns is None else (now_ns - self._last_ns) / 1e9
        self._last_ns = now_ns
        # A stalled loop must not make the feet jump: never integrate more than 3 periods.
        dt = clip_scalar(dt, 0.0, 3 * period)
        self._observe_bridge(now_ns)  # before the commands: a stop may arm only a ready gait
        measured = self._measured(now_ns)
        velocity, pose, cmd = self._targets(now_ns)
        if not self._ready_to_stand(now_ns):
            return
        q = self.controller.step(dt, velocity, pose, measured, self._legs_follow)
        self.bus.publish(
            keys.JOINT_TARGETS,
            JointTargets(
                header=self.header(cmd.header.origin_stamp_ns if cmd else 0),
                positions_rad=[float(v) for v in q],
                commander=self.commander,
                input_source=cmd.input_source if cmd is not None else InputSource.NONE,
                armed=self.armed,
            ),
        )

    def health(self) -> tuple[HealthStatus, str]:
        c = self.controller
        arm = "armed" if self.armed else f"disarmed ({self.disarmed_because})"
        detail = (
            f"{arm}; walking={c.walking} unreachable_ticks={c.unreachable} expired={self.expired}"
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
    run_service(
        lambda bus: GaitService(bus, GaitSettings()),
        realtime_priority=REALTIME_PRIORITY,
        core=Core.PATH,
    )
