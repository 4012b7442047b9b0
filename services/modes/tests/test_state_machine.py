"""Every (state, trigger) pair of the transition table, and the debouncer and watchdog."""

from __future__ import annotations

import pytest

from hyperpalm_modes.state_machine import (
    IDLE,
    Action,
    Debouncer,
    State,
    Trigger,
    Watchdog,
    active,
    armed,
    step,
)
from hyperpalm_schemas import ControlMode, GestureLabel

LIN, ANG, BOTH = ControlMode.LINEAR, ControlMode.ANGULAR, ControlMode.BOTH
T = Trigger
N, E, S = Action.NONE, Action.ENGAGE, Action.STOP
DROP = (T.HAND_LOST, T.GESTURE_NONE, T.LOW_QUALITY, T.STALE, T.UNSAFE)

# (state, trigger, state after, action) for every state and trigger: written out, not derived.
TABLE: list[tuple[State, Trigger, State, Action]] = [
    (IDLE, T.ONE, armed(LIN), N),
    (IDLE, T.TWO, armed(ANG), N),
    (IDLE, T.THREE, armed(BOTH), N),
    (IDLE, T.OPEN, IDLE, N),
    (IDLE, T.CLOSE, IDLE, N),
    (IDLE, T.DISARM, IDLE, N),
    *[(IDLE, d, IDLE, N) for d in DROP],
]
for m in (LIN, ANG, BOTH):
    TABLE += [
        (armed(m), T.ONE, armed(LIN), N),
        (armed(m), T.TWO, armed(ANG), N),
        (armed(m), T.THREE, armed(BOTH), N),
        (armed(m), T.OPEN, active(m), E),
        (armed(m), T.CLOSE, armed(m), N),
        (armed(m), T.DISARM, IDLE, N),
        *[(armed(m), d, armed(m), N) for d in DROP],
        (active(m), T.ONE, active(m), N),
        (active(m), T.TWO, active(m), N),
        (active(m), T.THREE, active(m), N),
        (active(m), T.OPEN, active(m), N),
        (active(m), T.CLOSE, armed(m), S),
        (active(m), T.DISARM, active(m), N),
        *[(active(m), d, armed(m), S) for d in DROP],
    ]


def test_table_covers_every_state_and_trigger() -> None:
    states = {IDLE} | {f(m) for f in (armed, active) for m in (LIN, ANG, BOTH)}
    assert {(s, t) for s, t, _, _ in TABLE} == {(s, t) for s in states for t in Trigger}


@pytest.mark.parametrize(("before", "trigger", "after", "action"), TABLE, ids=str)
def test_transition(before: State, trigger: Trigger, after: State, action: Action) -> None:
    t = step(before, trigger)
    assert (t.after, t.action) == (after, action)
    assert t.changed == (before != after)
    assert t.reason


@pytest.mark.parametrize("m", [LIN, ANG, BOTH])
def test_open_without_a_usable_pose_does_not_engage(m: ControlMode) -> None:
    t = step(armed(m), T.OPEN, can_engage=False)
    assert (t.after, t.action) == (armed(m), N)
    assert "ignored" in t.reason


def test_mode_switch_while_active_is_refused_with_a_reason() -> None:
    t = step(active(LIN), T.TWO)
    assert t.after == active(LIN)
    assert "Close" in t.reason


def test_debouncer_confirms_after_n_frames_but_close_at_once() -> None:
    d = Debouncer(3)
    assert [d.push(GestureLabel.ONE) for _ in range(4)] == [None, None, T.ONE, T.ONE]
    assert d.push(GestureLabel.OPEN) is None
    assert d.push(GestureLabel.CLOSE) is T.CLOSE
    assert d.push(GestureLabel.NONE) is None
    assert d.push(GestureLabel.OPEN) is None  # a None in between restarts the count
    assert d.push(GestureLabel.OPEN) is None
    assert d.push(GestureLabel.OPEN) is T.OPEN
    d.reset()
    assert d.push(GestureLabel.OPEN) is None


def test_watchdog_times_out_per_problem_from_the_last_good_frame() -> None:
    w = Watchdog({T.HAND_LOST: 0.2, T.STALE: 0.2, T.GESTURE_NONE: 0.5, T.LOW_QUALITY: 0.3})
    w.ok(0)
    assert w.expired(150_000_000) is None
    assert w.expired(250_000_000) is T.STALE  # nothing arrived at all
    w.bad(T.GESTURE_NONE)
    assert w.expired(450_000_000) is None
    assert w.expired(550_000_000) is T.GESTURE_NONE
    w.bad(T.LOW_QUALITY)
    assert w.expired(310_000_000) is T.LOW_QUALITY
    w.ok(1_000_000_000)
    assert w.expired(1_100_000_000) is None
