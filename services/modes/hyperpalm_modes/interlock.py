"""The interlock between the operator's hand and the robot: whether an Open may engage, and
whether driving must stop (pure, time passed in).

An Open engages only when all of these hold, and driving stops when one of them fails:
- the servo bridge reported, recently, that the robot is ready (torque on, following, no
  e-stop, no watchdog, no ramp; once driving, only an interruption or silence stops it);
- the hand was seen not Open since the robot became ready: a new Open edge, so no reset,
  restart or watchdog sit ever resumes motion under a hand that stayed open;
- the camera-to-command path is fast enough to steer by: landmark frames at ``min_input_hz``
  or more, and frames no older than ``max_latency_ms`` when they arrive (rate and latency stop
  driving only once they stay out of bounds for ``grace_s``, so one slow frame does not);
- the operator PC's and the robot's clocks agree within ``max_clock_offset_ms`` when measured.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from hyperpalm_runtime.clock import ClockSample
from hyperpalm_schemas import SafetyState


@dataclass(frozen=True)
class Limits:
    min_input_hz: float = 15.0
    max_latency_ms: float = 150.0
    max_clock_offset_ms: float = 100.0
    robot_timeout_s: float = 2.0
    """A safety state older than this (by receipt) says nothing: the robot counts as unready."""
    grace_s: float = 0.3


class Interlock:
    """Tracks the robot's readiness, the input's rate and latency, and the clock offset."""

    def __init__(self, limits: Limits) -> None:
        self.limits = limits
        self.robot: SafetyState | None = None
        self._robot_seen_ns = 0
        self.released = False
        """A frame that was not Open arrived while the robot was ready."""
        self._frames: deque[int] = deque(maxlen=256)
        self._latencies: deque[tuple[int, float]] = deque(maxlen=64)
        self.clock: ClockSample | None = None
        self._unsafe_since: int | None = None

    # --- inputs ------------------------------------------------------------------------
    def robot_state(self, now_ns: int, state: SafetyState) -> bool:
        """A safety state from the bridge; True if it interrupts driving (needs a new Open)."""
        self.robot, self._robot_seen_ns = state, now_ns
        interrupted = state.interrupted or not state.commander_armed
        if interrupted:
            self.released = False
        return interrupted

    def frame(self, now_ns: int, origin_stamp_ns: int) -> None:
        """A landmark frame's gesture arrived (hand or not)."""
        self._frames.append(now_ns)
        if origin_stamp_ns > 0:
            self._latencies.append((now_ns, (now_ns - origin_stamp_ns) / 1e6))

    def label(self, now_ns: int, is_open: bool) -> None:
        """The state machine has acted on a frame's gesture: a frame that is not Open, while
        the robot is ready, makes the next Open an edge."""
        if not is_open and self.robot_ready(now_ns):
            self.released = True

    def stopped(self) -> None:
        """Driving stopped (Close, a dropout, an interruption): engage again only on a new Open."""
        self.released = False

    def clock_sample(self, sample: ClockSample | None) -> None:
        """A new clock measurement. One whose round trip is longer than twice the bound cannot
        tell the offset within the bound (the reply may have come at any point of it): kept out."""
        if sample is not None and sample.rtt_ms <= 2 * self.limits.max_clock_offset_ms:
            self.clock = sample

    # --- measures ----------------------------------------------------------------------
    def robot_ready(self, now_ns: int) -> bool:
        fresh = now_ns - self._robot_seen_ns <= self.limits.robot_timeout_s * 1e9
        return self.robot is not None and fresh and self.robot.ready

    def input_hz(self, now_ns: int) -> float:
        """Landmark frames per second over the last second (0 with fewer than two)."""
        while self._frames and now_ns - self._frames[0] > 1_000_000_000:
            self._frames.popleft()
        n = len(self._frames)
        if n < 2:
            return 0.0
        # A pipeline that stopped altogether shows in the time since the newest frame too.
        span = max(self._frames[-1] - self._frames[0], now_ns - self._frames[-1], 1)
        return (n - 1) / (span / 1e9)

    def latency_ms(self, now_ns: int) -> float | None:
        """The median age of the frames that arrived in the last half second."""
        recent = sorted(ms for t, ms in self._latencies if now_ns - t <= 500_000_000)
        return recent[len(recent) // 2] if recent else None

    # --- decisions ---------------------------------------------------------------------
    def _robot_problem(self, now_ns: int, engaging: bool) -> str:
        """Why the robot is unfit: to engage, anything short of ready; to go on driving, an
        interruption (a watchdog hold while driving is the gait's hiccup, which the bridge
        rides out; it only keeps a new Open from engaging)."""
        state = self.robot
        if state is None:
            return "no safety state from the robot yet"
        if now_ns - self._robot_seen_ns > self.limits.robot_timeout_s * 1e9:
            return "the robot's safety state is silent"
        if not state.ready if engaging else state.interrupted:
            return f"robot not ready ({state.layer.value}): {state.reason}"[:150]
        if not state.commander_armed:
            # The gait disarmed on something this side may not have seen (a message lost on a
            # link that came back): stop, so that its next stop arms it, then a new Open.
            return "the gait waits for a stop before it walks again"
        return ""

    def _clock_problem(self) -> str:
        c, bound = self.clock, self.limits.max_clock_offset_ms
        # The reply came at some point of the round trip: only an offset past the bound by more
        # than half of it is surely one, so a loaded machine's slow replies never stop driving.
        if c is not None and abs(c.offset_ms) - c.rtt_ms / 2 > bound:
            return f"operator and robot clocks {c.offset_ms:+.0f} ms apart (> {bound:g} ms)"
        return ""

    def _input_problem(self, now_ns: int) -> str:
        hz, lim = self.input_hz(now_ns), self.limits
        if hz < lim.min_input_hz:
            return f"landmarks at {hz:.1f} Hz (< {lim.min_input_hz:g} Hz)"
        latency = self.latency_ms(now_ns)
        if latency is not None and latency > lim.max_latency_ms:
            return f"camera to command {latency:.0f} ms (> {lim.max_latency_ms:g} ms)"
        return ""

    def unsafe(self, now_ns: int) -> str:
        """Why control is unsafe whatever the operator does ('' if it is not): the input path
        or the clocks. Reported as degraded health."""
        return self._clock_problem() or self._input_problem(now_ns)

    def blocked(self, now_ns: int) -> str:
        """Why an Open may not engage now ('' if it may)."""
        problem = self._robot_problem(now_ns, engaging=True) or self.unsafe(now_ns)
        if problem:
            return problem
        return "" if self.released else "waiting for a new Open (lower the hand or close it first)"

    def must_stop(self, now_ns: int) -> str:
        """Why driving must stop now ('' if it may go on)."""
        problem = self._robot_problem(now_ns, engaging=False) or self._clock_problem()
        if problem:
            return problem
        slow = self._input_problem(now_ns)
        if not slow:
            self._unsafe_since = None
            return ""
        if self._unsafe_since is None:
            self._unsafe_since = now_ns
        return slow if now_ns - self._unsafe_since >= self.limits.grace_s * 1e9 else ""
