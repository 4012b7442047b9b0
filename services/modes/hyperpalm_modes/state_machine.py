"""The paper's mode state machine, its debouncer and its dropout watchdog (pure, no bus).

IDLE --One/Two/Three--> ARMED(mode) --Open--> ACTIVE(mode) --Close or dropout--> ARMED(mode).
Modes switch only while not active; Close acts on its first frame, the others once confirmed.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

from hyperpalm_schemas import ControlMode, GestureLabel, ModePhase


@dataclass(frozen=True)
class State:
    phase: ModePhase = ModePhase.IDLE
    mode: ControlMode = ControlMode.NONE

    def __str__(self) -> str:
        return self.phase.value if self.phase is ModePhase.IDLE else f"{self.phase}({self.mode})"


IDLE = State()


def armed(mode: ControlMode) -> State:
    return State(ModePhase.ARMED, mode)


def active(mode: ControlMode) -> State:
    return State(ModePhase.ACTIVE, mode)


class Trigger(StrEnum):
    """What can move the machine: a confirmed gesture, or a condition that lasted too long."""

    ONE = "One"
    TWO = "Two"
    THREE = "Three"
    OPEN = "Open"
    CLOSE = "Close"
    HAND_LOST = "hand_lost"
    GESTURE_NONE = "gesture_none"
    LOW_QUALITY = "low_quality"
    STALE = "stale"
    UNSAFE = "unsafe"
    """The robot is not ready, or the input path or the clocks make control unsafe."""
    DISARM = "disarm"


DROPOUTS = (
    Trigger.HAND_LOST,
    Trigger.GESTURE_NONE,
    Trigger.LOW_QUALITY,
    Trigger.STALE,
    Trigger.UNSAFE,
)
SELECT = {Trigger.ONE: ControlMode.LINEAR, Trigger.TWO: ControlMode.ANGULAR}
SELECT[Trigger.THREE] = ControlMode.BOTH


class Action(StrEnum):
    NONE = "none"
    ENGAGE = "engage"  # latch hand and body pose, start commanding
    STOP = "stop"  # publish a stop command now: zero velocity, hold the pose


@dataclass(frozen=True)
class Transition:
    before: State
    after: State
    trigger: Trigger
    action: Action
    reason: str

    @property
    def changed(self) -> bool:
        return self.before != self.after


def step(
    state: State, trigger: Trigger, can_engage: bool = True, why: str = "", pose_why: str = ""
) -> Transition:
    """The transition table. ``can_engage``: the Open frame has a fresh, good pose to latch
    (``pose_why``: why not); ``why``: the interlock's reason when it refuses an Open or stops
    driving."""

    def to(after: State, action: Action, reason: str) -> Transition:
        return Transition(state, after, trigger, action, reason)

    phase = state.phase
    if trigger in SELECT:
        mode = SELECT[trigger]
        if phase is ModePhase.ACTIVE:
            return to(state, Action.NONE, f"{trigger} ignored: Close before switching modes")
        if state == armed(mode):
            return to(state, Action.NONE, f"{mode} already armed")
        return to(armed(mode), Action.NONE, f"{trigger}: {mode} armed")
    if trigger is Trigger.OPEN:
        if phase is ModePhase.IDLE:
            return to(state, Action.NONE, "Open ignored: no mode armed")
        if phase is ModePhase.ACTIVE:
            return to(state, Action.NONE, "driving")
        if not can_engage:
            detail = f" ({pose_why})" if pose_why else ""
            return to(state, Action.NONE, f"Open ignored: no usable hand pose to latch{detail}")
        if why:
            return to(state, Action.NONE, f"Open ignored: {why}")
        return to(active(state.mode), Action.ENGAGE, f"Open: {state.mode} engaged")
    if trigger is Trigger.CLOSE:
        if phase is ModePhase.ACTIVE:
            return to(armed(state.mode), Action.STOP, "Close: stopped")
        return to(state, Action.NONE, "Close: already stopped")
    if trigger in DROPOUTS:
        if phase is ModePhase.ACTIVE:
            detail = f"stopped: {why}" if why else f"{trigger} too long: stopped"
            return to(armed(state.mode), Action.STOP, detail)
        return to(state, Action.NONE, f"{trigger} while not active")
    # DISARM: armed with no hand for a long time; a stray Open later must not engage.
    if phase is ModePhase.ARMED:
        return to(IDLE, Action.NONE, "no hand for too long: disarmed")
    return to(state, Action.NONE, "disarm ignored")


class Debouncer:
    """Turns per-frame labels into triggers: Close at once, the others after N equal frames."""

    def __init__(self, confirm_frames: int) -> None:
        self.confirm_frames = confirm_frames
        self.label = GestureLabel.NONE
        self.count = 0

    def push(self, label: GestureLabel) -> Trigger | None:
        """The confirmed trigger for this frame (repeated while the label holds), or None."""
        if label == self.label:
            self.count += 1
        else:
            self.label, self.count = label, 1
        if label is GestureLabel.NONE:
            return None
        needed = 1 if label is GestureLabel.CLOSE else self.confirm_frames
        return Trigger(label.value) if self.count >= needed else None

    def reset(self) -> None:
        self.label, self.count = GestureLabel.NONE, 0


class Watchdog:
    """While active: since when the input has been unfit to drive, and why."""

    def __init__(self, timeouts_s: dict[Trigger, float]) -> None:
        self.timeouts_ns = {t: int(v * 1e9) for t, v in timeouts_s.items()}
        self.since_ns = 0
        self.problem: Trigger | None = None
        self.detail = ""
        """What the latest unfit frame showed, for the stop's reason (e.g. the pose's note)."""

    def ok(self, now_ns: int) -> None:
        """A frame fit to drive arrived."""
        self.since_ns, self.problem, self.detail = now_ns, None, ""

    def bad(self, problem: Trigger, detail: str = "") -> None:
        """The latest frame cannot drive; the clock keeps running from the last good one."""
        self.problem, self.detail = problem, detail

    def expired(self, now_ns: int) -> Trigger | None:
        # With no frames at all the last problem stands, or none: missing input counts as stale.
        problem = self.problem or Trigger.STALE
        return problem if now_ns - self.since_ns > self.timeouts_ns[problem] else None
