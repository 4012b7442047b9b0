"""Property tests over random gesture/pose streams: the safety invariants of the service."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hyperpalm_modes.mapping import FIELDS, VELOCITIES
from hyperpalm_modes.testing import TICK_NS, L, Rig, quat_axis
from hyperpalm_schemas import BodyCommand, ModePhase

POSE_FIELDS = [f for f in FIELDS if f not in VELOCITIES]
LABELS = [L.ONE, L.TWO, L.THREE, L.OPEN, L.OPEN, L.OPEN, L.CLOSE, L.NONE]


@dataclass(frozen=True)
class F:
    label: L
    pos: tuple[float, float, float]
    quat: tuple[float, float, float, float]
    quality: float
    hand: bool
    pose: bool
    age_ns: int
    ticks: int


offset = st.floats(-0.3, 0.3)
frames = st.builds(
    F,
    label=st.sampled_from(LABELS),
    pos=st.tuples(offset, offset, st.floats(0.2, 0.8)),
    quat=st.builds(
        quat_axis,
        st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(0.1, 1)),
        st.floats(-90, 90),
    ),
    quality=st.sampled_from([0.9, 0.9, 0.9, 0.2]),
    hand=st.sampled_from([True, True, True, False]),
    pose=st.sampled_from([True, True, True, False]),
    age_ns=st.sampled_from([0, 0, 0, 0, 300_000_000]),
    ticks=st.integers(1, 4),
)


def _f(label: L, pos: tuple[float, float, float] = (0.0, 0.0, 0.5), deg: float = 0.0) -> F:
    return F(label, pos, quat_axis((0.3, 0.5, 1.0), deg), 0.9, True, True, 0, 2)


ENGAGE = [_f(L.THREE), _f(L.THREE), _f(L.OPEN), _f(L.OPEN)]
# Drive the body pose away from nominal and stop: what follows re-engages from a held pose.
MOVED = [*ENGAGE, *[_f(L.OPEN, (0.05, -0.12, 0.4), 30.0)] * 8, _f(L.CLOSE)]
# Runs of equal frames, as a held gesture gives: confirmations and engagements happen often.
runs = st.lists(st.tuples(frames, st.integers(1, 6)), min_size=1, max_size=25)
sessions = st.tuples(st.sampled_from([[], ENGAGE, MOVED]), runs).map(
    lambda t: t[0] + [f for f, n in t[1] for _ in range(n)]
)
overrides = st.fixed_dictionaries(
    {
        "confirm_frames": st.integers(1, 3),
        "vx_gain": st.sampled_from([2.5, 100.0]),
        "turn_gain": st.sampled_from([4.0, 100.0]),
        "roll_gain": st.sampled_from([0.6, 5.0]),
        "z_gain": st.sampled_from([0.5, 5.0]),
    }
)
PROPS = settings(max_examples=75, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@dataclass
class Tick:
    active_before: bool
    active_after: bool
    close_sent: bool
    cmds: list[BodyCommand]


def run(rig: Rig, session: list[F]) -> list[Tick]:
    out = []
    for f in session:
        rig.send(f.label, f.pos, f.quat, f.quality, f.hand, f.pose, f.age_ns)
        for i in range(f.ticks):
            before = rig.phase is ModePhase.ACTIVE
            rig.tick()
            after = rig.phase is ModePhase.ACTIVE
            out.append(Tick(before, after, i == 0 and f.label is L.CLOSE, rig.take()))
    return out


def still(c: BodyCommand) -> bool:
    return c.stop and all(getattr(c, v) == 0.0 for v in VELOCITIES)


@PROPS
@given(sessions, overrides)
def test_no_motion_command_when_not_active(session: list[F], kw: dict[str, Any]) -> None:
    prev = None
    for t in run(Rig.make(**kw), session):
        for c in t.cmds:
            if not t.active_after:
                assert still(c)
            if c.stop and prev is not None:  # a stop holds the pose exactly
                assert all(getattr(c, f) == getattr(prev, f) for f in POSE_FIELDS)
            prev = c


@PROPS
@given(sessions, overrides)
def test_close_always_stops_within_one_message(session: list[F], kw: dict[str, Any]) -> None:
    for t in run(Rig.make(**kw), session):
        if t.close_sent and t.active_before:
            assert not t.active_after
            assert t.cmds and still(t.cmds[0])
            assert all(still(c) for c in t.cmds)


@PROPS
@given(sessions, overrides)
def test_commands_never_exceed_limits(session: list[F], kw: dict[str, Any]) -> None:
    rig = Rig.make(**kw)
    s = rig.settings
    caps = {
        "vx_mps": s.vx_max,
        "vy_mps": s.vy_max,
        "yaw_rate_rps": s.turn_max,
        "x_m": 0.0,
        "y_m": 0.0,
        "z_m": s.z_max,
        "roll_rad": s.roll_max,
        "pitch_rad": s.pitch_max,
        "yaw_rad": s.yaw_max,
    }
    # bus.messages decodes, so each command also passed the schema's own validation.
    for t in run(rig, session):
        for c in t.cmds:
            for f, cap in caps.items():
                assert abs(getattr(c, f)) <= cap + 1e-12, f


@PROPS
@given(sessions, overrides)
def test_no_jump_at_engage_or_ever(session: list[F], kw: dict[str, Any]) -> None:
    rig = Rig.make(**kw)
    dt = TICK_NS / 1e9
    rate = rig.svc.clutch.mapper.slew_rates
    prev = None
    for t in run(rig, session):
        for c in t.cmds:
            if prev is not None:
                for f in POSE_FIELDS:
                    assert abs(getattr(c, f) - getattr(prev, f)) <= rate[f] * dt + 1e-9, f
                for f in VELOCITIES:  # velocities may drop to zero at a stop, never jump up
                    if not c.stop:
                        assert abs(getattr(c, f)) <= abs(getattr(prev, f)) + rate[f] * dt + 1e-9
            if t.active_after and not t.active_before and not c.stop:
                assert all(getattr(c, v) == 0.0 for v in VELOCITIES)  # engage starts still
                if prev is not None:
                    assert all(getattr(c, f) == getattr(prev, f) for f in POSE_FIELDS)
            prev = c
