"""The clutch: frames, the robot's state and time in; what to command out (pure, no bus).

It runs the state machine on paired frames (debounced, through the dropout watchdog), asks the
interlock whether an Open may engage and whether driving must stop, latches the hand and body
pose on engaging, and maps the hand's motion since then to a slewed body command. The service
only drains its inputs into it and publishes what it returns (Pupper's
``Controller.run(state, command)``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from hyperpalm_modes.events import EventLog
from hyperpalm_modes.interlock import Interlock, Limits
from hyperpalm_modes.mapping import Mapper, Motion, hand_delta
from hyperpalm_modes.nodepth import continues, frame_problem, nodepth_settings, pose_problem
from hyperpalm_modes.pairing import Frame, too_old
from hyperpalm_modes.preview import PreviewGate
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
from hyperpalm_schemas import GestureLabel, HandPose, ModePhase, PreviewConfirm, SafetyState


@dataclass(frozen=True)
class Stop:
    """Publish a stop now (zero velocity, ``motion``'s pose held), for this camera frame."""

    motion: Motion
    origin_stamp_ns: int


@dataclass(frozen=True)
class Drive:
    """Publish a motion command, derived from this camera frame."""

    motion: Motion
    origin_stamp_ns: int


class Clutch:
    """The modes service's decisions; every method takes the time it acts at."""

    def __init__(self, s: ModesSettings) -> None:
        self.s = s
        self.mapper = Mapper(s)
        self.nodepth_mapper = Mapper(nodepth_settings(s))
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
        self.interlock = Interlock(
            Limits(
                min_input_hz=s.min_input_hz,
                max_latency_ms=s.max_latency_ms,
                max_clock_offset_ms=s.max_clock_offset_ms,
                robot_timeout_s=s.robot_timeout_s,
                grace_s=s.unsafe_grace_s,
            )
        )
        self.log = EventLog(s.event_log_size)
        self.commanded = Motion()
        """The last command's fields: slew state while active, the pose a stop holds."""
        self.gate = PreviewGate(s)
        self.target = Motion()
        """Where the hand asks the robot to be (the would-be command while the gate holds)."""
        self._latched_hand: HandPose | None = None
        self._latched_body = Motion()
        self._drive: HandPose | None = None
        self.last_gesture = GestureLabel.NONE
        self._prev_trigger: Trigger | None = None
        self._last_hand_ns = 0
        self.refused = ""
        """Why the last Open could not engage on its pose ('' if it could or was no Open)."""
        self.reason = "started"
        self.transitions = 0
        self.changed = False
        """The state changed since the service last published it (it clears this)."""

    @property
    def no_depth(self) -> bool:
        """Driving (active) on a latch without depth: the no-depth gains apply."""
        return self._latched_hand is not None and not self._latched_hand.has_depth

    # --- inputs ------------------------------------------------------------------------
    def robot(self, now_ns: int, state: SafetyState) -> Stop | None:
        """A safety state from the bridge. Once the robot is ready again after not being so,
        a stop at once: it is what arms the gait, so the next Open can drive."""
        was_ready = self.interlock.robot_ready(now_ns)
        if self.interlock.robot_state(now_ns, state):
            # Whatever the body held before, it starts from neutral once the robot is back.
            self.commanded = self._latched_body = Motion()
        if self.interlock.robot_ready(now_ns) and not was_ready:
            return Stop(self.commanded.held(), 0)
        return None

    def frame(self, frame: Frame, now_ns: int) -> Stop | None:
        """One paired camera frame; a stop to publish if it stopped driving."""
        g = frame.gesture
        why = frame_problem(frame, now_ns, self.s)
        active = self.state.phase is ModePhase.ACTIVE
        latched, p = self._latched_hand, frame.pose
        detail = continues(latched, p) if active and why is None and latched and p else ""
        if detail:
            why = Trigger.LOW_QUALITY  # not the hand's motion: hold, then stop
        if why is Trigger.STALE:
            # Old input never drives, arms or engages; an old Close may still stop.
            if active:
                self.watchdog.bad(why)
            if g.label is GestureLabel.CLOSE:
                return self._apply(step(self.state, Trigger.CLOSE), now_ns, frame)
            return None
        self.last_gesture = g.label
        if g.hand_present:
            self._last_hand_ns = now_ns
        if active:
            if why is None:
                self.watchdog.ok(now_ns)
                self._drive = frame.pose
            else:  # the stop, if it lasts, names what the latest such frame showed
                shown = detail or pose_problem(frame, why, self.s)
                self.watchdog.bad(why, "" if shown == str(why) else shown)
        trigger = self.debounce.push(g.label)
        edge = trigger is not None and trigger != self._prev_trigger
        self._prev_trigger = trigger
        out = None
        if trigger is not None:
            blocked = self.interlock.blocked(now_ns) if trigger is Trigger.OPEN else ""
            pose_why = pose_problem(frame, why, self.s) if why is not None else ""
            t = step(self.state, trigger, can_engage=why is None, why=blocked, pose_why=pose_why)
            refusing = trigger is Trigger.OPEN and self.state.phase is ModePhase.ARMED
            self.refused = f"Open refused: {pose_why}" if refusing and pose_why else ""
            out = self._apply(t, now_ns, frame, edge)
        self.interlock.label(now_ns, g.label is GestureLabel.OPEN)
        return out

    # --- the tick ----------------------------------------------------------------------
    def tick(self, now_ns: int, dt: float) -> Stop | Drive | None:
        """Timeouts and the interlock, then the command while active (None when inactive:
        the service repeats a hold on its own period)."""
        if self.state.phase is ModePhase.ACTIVE:
            unsafe = self.interlock.must_stop(now_ns)
            expired = self.watchdog.expired(now_ns)
            if unsafe:
                return self._apply(step(self.state, Trigger.UNSAFE, why=unsafe), now_ns, None)
            if expired is not None:
                why = f"{expired} too long ({self.watchdog.detail})" if self.watchdog.detail else ""
                return self._apply(step(self.state, expired, why=why[:200]), now_ns, None)
            return self._command(now_ns, dt)
        if (
            self.state.phase is ModePhase.ARMED
            and now_ns - self._last_hand_ns > self.s.disarm_after_s * 1e9
        ):
            self._apply(step(self.state, Trigger.DISARM), now_ns, None)
        return None

    def confirm(self, msg: PreviewConfirm) -> str:
        """The operator's confirm of a previewed engagement; '' if it released it, else why
        it did not (an old engagement, nothing held)."""
        return self.gate.confirm(msg)

    @property
    def mapper_in_use(self) -> Mapper:
        return self.nodepth_mapper if self.no_depth else self.mapper

    def hold(self) -> Stop:
        """The stop repeated while not driving: zero velocity, the pose held."""
        self.commanded = self.commanded.held()
        return Stop(self.commanded, 0)

    # --- decisions ---------------------------------------------------------------------
    def _apply(
        self, t: Transition, now_ns: int, frame: Frame | None, edge: bool = True
    ) -> Stop | None:
        if t.action is Action.ENGAGE and frame is not None and frame.pose is not None:
            self._latched_hand = self._drive = frame.pose
            if not frame.pose.has_depth:
                t = replace(t, reason=f"{t.reason} without depth: no-depth gains and limits")
            self._latched_body = self.commanded = self.target = self.commanded.held()
            self.watchdog.ok(now_ns)
            self.gate.engage(now_ns)
        self.state = t.after
        out = None
        if t.action is Action.STOP:
            self.interlock.stopped()
            self.commanded = self.commanded.held()
            out = Stop(self.commanded, frame.origin_stamp_ns if frame is not None else 0)
            self._drive = self._latched_hand = None
            self.target = self.commanded
            self.gate.stop()
            self.debounce.reset()
            self._prev_trigger = None
        if t.changed or t.action is not Action.NONE or edge:
            self.log.record(t, now_ns)
        if t.changed:
            self.transitions += 1
            self.reason = t.reason
            self.changed = True
        return out

    def _command(self, now_ns: int, dt: float) -> Drive:
        pose, latched = self._drive, self._latched_hand
        mapper = self.nodepth_mapper if self.no_depth else self.mapper
        fresh = pose is not None and not too_old(pose, now_ns, self.s)
        if self.watchdog.problem is None and fresh and pose is not None and latched is not None:
            delta = hand_delta(latched, pose, self.mapper.axes)
            target = mapper.target(self.state.mode, delta, self._latched_body)
        else:  # a short dropout: slow to a standstill and hold the pose until it ends or times out
            target = self.commanded.held()
        self.target = target
        if self.gate.holding:  # the robot holds; the would-be command is only shown
            self.gate.hand(pose if fresh else None, target, self.commanded, now_ns)
            self.commanded = self.commanded.held()
        else:
            self.commanded = mapper.slew(self.commanded, target, dt)
        return Drive(self.commanded, pose.header.origin_stamp_ns if pose is not None else 0)
