"""Whether a frame's pose can be trusted: agreement with the landmarks' own geometry, and
continuity with the frames before it (pure; time passed in).

A pose that fails any check is still returned, with a quality below ``DRIVE_QUALITY``, so the
modes service holds instead of following it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hyperpalm_pose.geometry import F64, palm_frame, vector_norm
from hyperpalm_schemas.rotations import geodesic_deg

DRIVE_QUALITY = 0.5
"""The modes service's default ``min_quality``; an untrusted frame's quality stays under it."""
UNTRUSTED_QUALITY = 0.3
"""The quality an untrusted frame gets at most."""


def world_axes(world_m: F64 | None) -> F64 | None:
    """The world landmarks' own palm frame (hand axes as columns); None without them."""
    if world_m is None or not np.isfinite(world_m).all():
        return None
    return palm_frame(np.asarray(world_m, dtype=np.float64))[1]


def world_normal_deg(normal: F64, axes: F64 | None) -> float:
    """Angle between a palm normal and the world landmarks' own palm normal (``axes`` from
    ``world_axes``); 0 without them.

    Both follow the same palm-side rule (``palm_normal_sign``), so a normal on the wrong side
    of the palm shows as about 180°."""
    if axes is None:
        return 0.0
    return math.degrees(math.acos(min(max(float(np.dot(normal, axes[:, 2])), -1.0), 1.0)))


def world_rotation_deg(rotation: F64, axes: F64 | None) -> float:
    """Angle between a hand rotation and the world landmarks' own palm frame (``axes`` from
    ``world_axes``); 0 without them."""
    if axes is None:
        return 0.0
    return geodesic_deg(rotation, axes)


@dataclass(frozen=True)
class MotionLimits:
    """What a hand can do between two frames: beyond this the pose is wrong, not the hand."""

    max_speed_mps: float = 1.5
    max_turn_dps: float = 600.0
    slack_m: float = 0.012
    """Noise allowance on top of the speed (landmark jitter, depth noise)."""
    slack_deg: float = 8.0
    confirm_frames: int = 6
    """Frames that agree with each other but not with the track: the track was wrong, restart."""


@dataclass
class MotionGate:
    """Continuity with the last trusted pose; ``track`` counts restarts of continuity."""

    limits: MotionLimits = field(default_factory=MotionLimits)
    track: int = 0
    _last: tuple[float, F64, F64] | None = None
    _candidates: list[tuple[float, F64, F64]] = field(default_factory=list)

    def reset(self) -> None:
        """A new track (the hand was lost): nothing to be continuous with."""
        if self._last is not None:
            self.track += 1
        self._last = None
        self._candidates = []

    def _within(self, a: tuple[float, F64, F64], b: tuple[float, F64, F64]) -> bool:
        lim = self.limits
        dt = min(max(b[0] - a[0], 1.0 / 60.0), 0.5)
        moved = vector_norm(b[1] - a[1])
        turned = geodesic_deg(b[2], a[2])
        return (
            moved <= lim.max_speed_mps * dt + lim.slack_m
            and turned <= lim.max_turn_dps * dt + lim.slack_deg
        )

    def check(self, t_s: float, position: F64, rotation: F64) -> tuple[bool, bool]:
        """(continuous, restarted): is this pose a possible motion from the last trusted one;
        restarted when frames that agree with each other replaced a track they could not
        have come from (the track was wrong)."""
        now = (t_s, position, rotation)
        if self._last is None:
            self._last = now
            return True, False
        if self._within(self._last, now):
            self._last = now
            self._candidates = []
            return True, False
        if self._candidates and not self._within(self._candidates[-1], now):
            self._candidates = []
        self._candidates.append(now)
        if len(self._candidates) >= self.limits.confirm_frames:
            self.track += 1
            self._last = now
            self._candidates = []
            return True, True
        return False, False
