"""The modes service: gestures and hand poses in, mode state and body commands out.

The interlock (interlock.py) gates engaging and stops driving on the robot's safety state, the
input's rate and latency and the clock offset to the robot, which a thread measures with the
robot's clock queryable.
"""

from __future__ import annotations

import logging
import threading
import time

from hyperpalm_modes.events import EventLog
from hyperpalm_modes.frames import Frame, Pairer, problem, too_old
from hyperpalm_modes.interlock import ClockSample, Interlock, Limits
from hyperpalm_modes.mapping import Mapper, Motion, hand_delta
from hyperpalm_modes.settings import ModesSettings
from hyperpalm_modes.state_machine import (
    IDLE,
    Action,
    Debouncer,
    Transition,
    Trigger,
    Watchdog,
    step,
)
from hyperpalm_runtime.bus import Bus
from hyperpalm_runtime.service import Service, run_service
from hyperpalm_runtime.settings import RuntimeSettings
from hyperpalm_schemas import (
    BodyCommand,
    ClockReply,
    GestureLabel,
    HandPose,
    HealthStatus,
    InputSource,
    ModePhase,
    ModeState,
    keys,
    now_ns,
)

log = logging.getLogger("hyperpalm.modes")

REALTIME_PRIORITY = 10
"""SCHED_FIFO priority asked for where permitted (below the gait, 20, and the servo bridge, 12):
a short burst per frame on the path from camera to joints, last before the robot."""


class ModesService(Service):
    """Runs the state machine on paired frames; commands at ``rate_hz`` while active."""

    name = "modes"
    rate_hz = 50.0
    tick_on_input = True  # a new gesture/pose is acted on at once, not at the next 20 ms tick

    def __init__(
        self, bus: Bus, settings: ModesSettings | None = None, probe_clock: bool = True
    ) -> None:
        """``probe_clock``: measure the clock offset to the robot on a thread (off in unit
        tests, which call ``probe_clock_once``)."""
        super().__init__(bus)
        s = self.s = settings or ModesSettings()
        self.mapper = Mapper(s)
        self.state = IDLE
        self.debounce = Debouncer(s.confirm_frames)
        self.watchdog = Watchdog(
            {
                Trigger.HAND_LOST: s.hand_lost_timeout_s,
                Trigger.STALE: s.hand_lost_timeout_s,
                Trigger.GESTURE_NONE: s.gesture_none_timeout_s,
                Trigger.LOW_QUALITY: s.low_quality_timeout_s,
            }
        )
        self.pairer = Pairer(s.pair_wait_s, keep_s=s.max_age_s + s.pair_wait_s)
        self.log = EventLog(s.event_log_size)
        self._gestures = bus.events(keys.GESTURE, maxlen=64)
        self._poses = bus.events(keys.HAND_POSE, maxlen=64)
        self.interlock = Interlock(
            Limits(
                min_input_hz=s.min_input_hz,
                max_latency_ms=s.max_latency_ms,
                max_clock_offset_ms=s.max_clock_offset_ms,
                robot_timeout_s=s.robot_timeout_s,
                grace_s=s.unsafe_grace_s,
            )
        )
        # Every state in order: a short interruption (a ramp) must not hide behind a later one.
        self._robot = bus.events(keys.SAFETY_STATE, maxlen=64, wake=False)
        self._camera = bus.latest(keys.CAMERA_INFO, wake=False)
        self._input_source = InputSource.UNKNOWN
        self._clock_lock = threading.Lock()
        self._clock: ClockSample | None = None
        self._blocked = ""
        self.commanded = Motion()
        """The last command's fields: slew state while active, the pose a stop holds."""
        self._latched_hand: HandPose | None = None
        self._latched_body = Motion()
        self._drive: HandPose | None = None
        self._last_gesture = GestureLabel.NONE
        self._prev_trigger: Trigger | None = None
        self._last_hand_ns = 0
        self._last_input_ns: int | None = None
        self._last_tick_ns: int | None = None
        self._next_hold_ns = 0
        self._next_state_ns = 0
        self._reason = "started"
        self._transitions = 0
        self._state_msg = self._mode_state()
        # Replies come from a Zenoh thread: hand it the last published message, never build one.
        bus.declare_queryable(keys.modes_query_key(bus.robot), lambda: self._state_msg)
        self._stop = threading.Event()
        if probe_clock:
            threading.Thread(target=self._probe_clock_loop, name="clock-probe", daemon=True).start()

    # --- the clock offset to the robot (a thread: a query blocks) ------------------------
    def probe_clock_once(self, timeout_s: float = 0.5) -> ClockSample | None:
        """Ask the robot for its clock; the offset is its stamp minus our midpoint."""
        t0 = now_ns()
        reply = self.bus.query(keys.clock_query_key(self.bus.robot), ClockReply, timeout_s)
        t1 = now_ns()
        if reply is None:
            return None
        sample = ClockSample((reply.header.stamp_ns - (t0 + t1) / 2) / 1e6, (t1 - t0) / 1e6)
        with self._clock_lock:
            self._clock = sample
        return sample

    def _probe_clock_loop(self) -> None:
        while not self._stop.wait(self.s.clock_period_s):
            try:
                self.probe_clock_once()
            except Exception as exc:  # the bus closing at shutdown, or a transient error
                log.debug("clock probe failed: %s", exc)
                time.sleep(self.s.clock_period_s)

    def close(self) -> None:
        self._stop.set()

    # --- the loop --------------------------------------------------------------------
    def tick(self, now_ns: int) -> None:
        last = self._last_tick_ns
        dt = min(0.1, max(0.0, (now_ns - last) / 1e9)) if last is not None else 1.0 / 50.0
        self._last_tick_ns = now_ns
        self._observe_robot(now_ns)
        for g in self._gestures.drain():
            self.pairer.add_gesture(g)
            self._last_input_ns = now_ns
            self.interlock.frame(now_ns, g.header.origin_stamp_ns)
        for p in self._poses.drain():
            self.pairer.add_pose(p)
        for frame in self.pairer.ready(now_ns):
            self._on_frame(frame, now_ns)

        if self.state.phase is ModePhase.ACTIVE:
            unsafe = self.interlock.must_stop(now_ns)
            expired = self.watchdog.expired(now_ns)
            if unsafe:
                self._apply(step(self.state, Trigger.UNSAFE, why=unsafe), now_ns, None)
            elif expired is not None:
                self._apply(step(self.state, expired), now_ns, None)
        elif (
            self.state.phase is ModePhase.ARMED
            and now_ns - self._last_hand_ns > self.s.disarm_after_s * 1e9
        ):
            self._apply(step(self.state, Trigger.DISARM), now_ns, None)

        if self.state.phase is ModePhase.ACTIVE:
            self._command(now_ns, dt)
        elif now_ns >= self._next_hold_ns:
            self._publish_stop(now_ns, origin_stamp_ns=0)
        blocked = self.interlock.blocked(now_ns)
        if now_ns >= self._next_state_ns or blocked != self._blocked:
            self._blocked = blocked
            self._publish_state(now_ns)

    def _observe_robot(self, now_ns: int) -> None:
        with self._clock_lock:
            clock, self._clock = self._clock, None
        self.interlock.clock_sample(clock)
        info = self._camera.take()
        if info is not None:
            self._input_source = info.input_source
        was_ready = self.interlock.robot_ready(now_ns)
        for state in self._robot.drain():
            if self.interlock.robot_state(now_ns, state):
                # Whatever the body held before, it starts from neutral once the robot is back.
                self.commanded = self._latched_body = Motion()
        if self.interlock.robot_ready(now_ns) and not was_ready:
            self._publish_stop(now_ns, origin_stamp_ns=0)  # lets the gait arm at once

    def _on_frame(self, frame: Frame, now_ns: int) -> None:
        g = frame.gesture
        why = problem(frame, now_ns, self.s)
        active = self.state.phase is ModePhase.ACTIVE
        if why is Trigger.STALE:
            # Old input never drives, arms or engages; an old Close may still stop.
            if active:
                self.watchdog.bad(why)
            if g.label is GestureLabel.CLOSE:
                self._apply(step(self.state, Trigger.CLOSE), now_ns, frame)
            return
        self._last_gesture = g.label
        if g.hand_present:
            self._last_hand_ns = now_ns
        if active:
            if why is None:
                self.watchdog.ok(now_ns)
                self._drive = frame.pose
            else:
                self.watchdog.bad(why)
        trigger = self.debounce.push(g.label)
        edge = trigger is not None and trigger != self._prev_trigger
        self._prev_trigger = trigger
        if trigger is not None:
            blocked = self.interlock.blocked(now_ns) if trigger is Trigger.OPEN else ""
            t = step(self.state, trigger, can_engage=why is None, why=blocked)
            self._apply(t, now_ns, frame, edge)
        self.interlock.label(now_ns, g.label is GestureLabel.OPEN)

    def _apply(self, t: Transition, now_ns: int, frame: Frame | None, edge: bool = True) -> None:
        if t.action is Action.ENGAGE and frame is not None and frame.pose is not None:
            self._latched_hand = self._drive = frame.pose
            self._latched_body = self.commanded = self.commanded.held()
            self.watchdog.ok(now_ns)
        self.state = t.after
        if t.action is Action.STOP:
            self.interlock.stopped()
            self._publish_stop(now_ns, frame.origin_stamp_ns if frame is not None else 0)
            self._drive = self._latched_hand = None
            self.debounce.reset()
            self._prev_trigger = None
        if t.changed or t.action is not Action.NONE or edge:
            self.log.record(t, now_ns)
        if t.changed:
            self._transitions += 1
            self._reason = t.reason
            self._publish_state(now_ns)

    # --- output ----------------------------------------------------------------------
    def _command(self, now_ns: int, dt: float) -> None:
        pose, latched = self._drive, self._latched_hand
        fresh = pose is not None and not too_old(pose, now_ns, self.s)
        if self.watchdog.problem is None and fresh and pose is not None and latched is not None:
            delta = hand_delta(latched, pose, self.mapper.axes)
            target = self.mapper.target(self.state.mode, delta, self._latched_body)
        else:  # a short dropout: slow to a standstill and hold the pose until it ends or times out
            target = self.commanded.held()
        self.commanded = self.mapper.slew(self.commanded, target, dt)
        origin = pose.header.origin_stamp_ns if pose is not None else 0
        self.bus.publish(
            keys.BODY_COMMAND,
            BodyCommand(
                header=self.header(origin),
                ttl_ms=self.s.command_ttl_ms,
                input_source=self._input_source,
                **self.commanded.as_fields(),
            ),
        )

    def _publish_stop(self, now_ns: int, origin_stamp_ns: int) -> None:
        self.commanded = self.commanded.held()
        self.bus.publish(
            keys.BODY_COMMAND,
            BodyCommand(
                header=self.header(origin_stamp_ns),
                ttl_ms=self.s.hold_ttl_ms,
                stop=True,
                input_source=self._input_source,
                **self.commanded.as_fields(),
            ),
        )
        self._next_hold_ns = now_ns + int(self.s.hold_period_s * 1e9)

    def _mode_state(self) -> ModeState:
        return ModeState(
            header=self.header(),
            mode=self.state.mode,
            phase=self.state.phase,
            active=self.state.phase is ModePhase.ACTIVE,
            last_gesture=self._last_gesture,
            reason=self._reason[:200],
            transitions=self._transitions,
            blocked=self._blocked[:200],
        )

    def _publish_state(self, now_ns: int) -> None:
        self._state_msg = self._mode_state()
        self.bus.publish(keys.MODE_STATE, self._state_msg)
        self._next_state_ns = now_ns + int(self.s.state_period_s * 1e9)

    def health(self) -> tuple[HealthStatus, str]:
        last, now = self._last_input_ns, self._last_tick_ns
        if last is None or now is None or now - last > 1e9:
            return HealthStatus.DEGRADED, f"{self.state}: no gesture input"
        il = self.interlock
        latency = il.latency_ms(now)
        clock = il.clock
        measures = (
            f"landmarks {il.input_hz(now):.1f} Hz, camera to command "
            + (f"{latency:.0f} ms" if latency is not None else "-")
            + ", clock offset "
            + (f"{clock.offset_ms:+.1f} ms (rtt {clock.rtt_ms:.1f})" if clock else "unmeasured")
        )
        unsafe = il.unsafe(now)
        if unsafe:
            return HealthStatus.DEGRADED, f"{self.state}: cannot drive: {unsafe}; {measures}"
        blocked = f"; cannot engage: {self._blocked}" if self._blocked else ""
        detail = f"{self.state}{blocked}; {measures}; unpaired poses {self.pairer.unpaired}"
        return HealthStatus.OK, detail


def main() -> None:
    run_service(
        lambda bus: ModesService(bus, ModesSettings()), RuntimeSettings(), REALTIME_PRIORITY
    )
