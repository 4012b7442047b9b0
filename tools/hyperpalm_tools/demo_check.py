"""What ``hyperpalm demo --check`` asks of the robot: each of the paper's three modes engaged,
moved the simulated body its own way, and a Close stopped it (pure, times passed in).

An engagement runs from a mode state that is active to the first one that is not. Within it
the body's measured pose must change: linear moves the body (walks or changes height),
angular rotates it (roll, pitch or yaw), both does both. After the Close that ends it, the
body must come to rest: over ``rest window`` the body drifts less than ``max_rest_speed`` and
turns less than ``max_rest_turn``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from hyperpalm_schemas import BodyState, ControlMode, ModePhase, ModeState

MODES = (ControlMode.LINEAR, ControlMode.ANGULAR, ControlMode.BOTH)
GESTURE_OF = {ControlMode.LINEAR: "One", ControlMode.ANGULAR: "Two", ControlMode.BOTH: "Three"}


@dataclass(frozen=True)
class Thresholds:
    min_travel_m: float = 0.05
    """Horizontal travel, or ``min_lift_m`` of height, that counts as the body moved."""
    min_lift_m: float = 0.015
    min_turn_deg: float = 5.0
    """Change of roll, pitch or yaw that counts as the body rotated."""
    rest_window_s: tuple[float, float] = (1.0, 2.0)
    """Seconds after the Close over which the body must be at rest."""
    max_rest_speed: float = 0.04
    max_rest_turn: float = 4.0
    """deg/s."""


@dataclass(frozen=True)
class Pose:
    t_s: float
    x: float
    y: float
    z: float
    roll: float
    pitch: float
    yaw: float


def pose_of(t_s: float, body: BodyState) -> Pose:
    x, y, z = body.position_m
    roll, pitch, yaw = body.euler_deg
    return Pose(t_s, x, y, z, roll, pitch, yaw)


def _angle(a: float, b: float) -> float:
    """b - a in degrees, wrapped to (-180, 180]."""
    return (b - a + 180.0) % 360.0 - 180.0


@dataclass
class Engagement:
    mode: ControlMode
    start_s: float
    end_s: float | None = None
    closed: bool = False
    """Ended by a Close (not a dropout)."""
    travel_m: float = 0.0
    lift_m: float = 0.0
    turn_deg: float = 0.0
    rest: tuple[float, float] | None = None
    """(drift m/s, turn deg/s) over the rest window after the Close, once measured."""
    _first: Pose | None = None
    _rest_first: Pose | None = None

    def moved(self, th: Thresholds) -> bool:
        return self.travel_m >= th.min_travel_m or self.lift_m >= th.min_lift_m

    def rotated(self, th: Thresholds) -> bool:
        return self.turn_deg >= th.min_turn_deg

    def stopped(self, th: Thresholds) -> bool:
        return (
            self.closed
            and self.rest is not None
            and self.rest[0] <= th.max_rest_speed
            and self.rest[1] <= th.max_rest_turn
        )

    def shows_its_mode(self, th: Thresholds) -> bool:
        motion = {
            ControlMode.LINEAR: self.moved(th),
            ControlMode.ANGULAR: self.rotated(th),
            ControlMode.BOTH: self.moved(th) and self.rotated(th),
        }
        return motion.get(self.mode, False) and self.stopped(th)

    def describe(self) -> str:
        rest = f"rest {self.rest[0]:.3f} m/s {self.rest[1]:.1f}°/s" if self.rest else "rest -"
        return (
            f"{self.mode}: travel {self.travel_m:.2f} m, lift {self.lift_m * 100:.1f} cm, "
            f"turn {self.turn_deg:.1f}°, {'closed' if self.closed else 'dropped out'}, {rest}"
        )


@dataclass
class ModeCheck:
    """Feeds on mode states and body poses in time order; says which modes showed."""

    th: Thresholds = field(default_factory=Thresholds)
    engagements: list[Engagement] = field(default_factory=list)
    _active: Engagement | None = None
    _resting: Engagement | None = None

    def mode(self, t_s: float, state: ModeState) -> None:
        active = state.phase is ModePhase.ACTIVE
        if active and self._active is None:
            self._resting = None  # a new engagement ends the previous one's rest window
            self._active = Engagement(state.mode, t_s)
            self.engagements.append(self._active)
        elif not active and self._active is not None:
            e, self._active = self._active, None
            e.end_s, e.closed = t_s, state.reason.startswith("Close")
            self._resting = e if e.closed else None

    def body(self, p: Pose) -> None:
        e = self._active
        if e is not None:
            first = e._first = e._first or p
            e.travel_m = max(e.travel_m, math.hypot(p.x - first.x, p.y - first.y))
            e.lift_m = max(e.lift_m, abs(p.z - first.z))
            turns = (_angle(a, b) for a, b in zip(_rpy(first), _rpy(p), strict=True))
            e.turn_deg = max(e.turn_deg, *(abs(t) for t in turns))
        r = self._resting
        if r is None or r.end_s is None:
            return
        lo, hi = (r.end_s + w for w in self.th.rest_window_s)
        if p.t_s < lo:
            return
        if r._rest_first is None:
            r._rest_first = p
        a = r._rest_first
        span = p.t_s - a.t_s
        if span > 0:
            drift = math.hypot(p.x - a.x, p.y - a.y) / span
            turn = abs(_angle(a.yaw, p.yaw)) / span
            r.rest = (drift, turn)
        if p.t_s >= hi:
            self._resting = None

    def shown(self) -> dict[ControlMode, Engagement | None]:
        """Per mode: an engagement that showed it (moved its way, then stopped on Close)."""
        th = self.th
        return {
            m: next((e for e in self.engagements if e.mode is m and e.shows_its_mode(th)), None)
            for m in MODES
        }

    def passed(self) -> bool:
        return all(e is not None for e in self.shown().values())

    def problems(self) -> list[str]:
        found = []
        for mode, ok in self.shown().items():
            if ok is not None:
                continue
            tries = [e for e in self.engagements if e.mode is mode]
            if not tries:
                found.append(f"{mode} ({GESTURE_OF[mode]}) never engaged")
                continue
            why = "; ".join(e.describe() for e in tries[-3:])
            found.append(f"{mode} ({GESTURE_OF[mode]}) engaged but did not show: {why}")
        return found

    def summary(self) -> list[str]:
        return [
            f"  {mode:<8} {'shown' if e else 'NOT shown'}" + (f": {e.describe()}" if e else "")
            for mode, e in self.shown().items()
        ]


def _rpy(p: Pose) -> tuple[float, float, float]:
    return (p.roll, p.pitch, p.yaw)
