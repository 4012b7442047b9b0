"""A trot: diagonal leg pairs swing in turn; stance feet slide with the ground, swing feet land
at a Raibert neutral point matching the ground's speed, and the gait starts and stops between steps.

Feet live in the *stance frame*: the nominal body frame (origin at the nominal body centre,
level, heading with the robot). A foot on the ground moves in it at -(v + ω × p).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

from hyperpalm_robot.description import ROBOT, RobotDescription
from hyperpalm_robot.kinematics import nominal_feet
from hyperpalm_robot.small_arrays import clip, finite_or_zero, peak

T = TypeVar("T", float, np.ndarray)
PAIR_OFFSET = np.array([0.0, 0.5, 0.5, 0.0])
"""Phase offset per leg (fl, fr, rl, rr): fl+rr swing together, then fr+rl."""


@dataclass(frozen=True)
class GaitParams:
    """Timing, step shape and the velocity envelope of the trot."""

    period_s: float = 0.36
    """One full cycle: each diagonal pair swings once. With step_height_m it sets the swing
    legs' speed: 0.36 s and 35 mm ask the knees for up to 7.9 rad/s at the swing's steepest,
    which the controller's joint-speed cap trims to 80 % of no-load (5.6 rad/s). A slower,
    lower swing would need no trimming, but its feet slip more and the robot walks slower than
    commanded (figures in docs/benchmark.md)."""
    duty: float = 0.5
    """Fraction of the cycle a foot is on the ground."""
    step_height_m: float = 0.035
    max_vx_mps: float = 0.3
    max_vy_mps: float = 0.2
    max_yaw_rate_rps: float = 1.0
    accel_mps2: float = 0.6
    yaw_accel_rps2: float = 3.0
    start_threshold: float = 1e-3
    """|command| (m/s or rad/s) above which a standing robot starts stepping."""
    settle_tol_m: float = 0.003
    """Stop stepping once every foot is this close to its nominal place."""

    @property
    def stance_s(self) -> float:
        return self.period_s * self.duty

    @property
    def swing_fraction(self) -> float:
        return 1.0 - self.duty


def hermite(s: float, p0: T, p1: T, v: T, duration: float) -> T:
    """Cubic from p0 to p1 over s in [0, 1], leaving and arriving at velocity v (floats or
    arrays alike).

    With v the ground's velocity in the body frame, the foot leaves and meets the ground
    without a velocity jump (no scuff at lift-off, no slip at touchdown).
    """
    s2, s3 = s * s, s * s * s
    return (
        (2 * s3 - 3 * s2 + 1) * p0
        + (s3 - 2 * s2 + s) * duration * v
        + (-2 * s3 + 3 * s2) * p1
        + (s3 - s2) * duration * v
    )


def _approach(value: np.ndarray, target: np.ndarray, max_step: np.ndarray) -> np.ndarray:
    return value + clip(target - value, -max_step, max_step)


class TrotGait:
    """Foot positions (4, 3) in the stance frame for a walking velocity, one step at a time."""

    def __init__(self, params: GaitParams | None = None, robot: RobotDescription = ROBOT) -> None:
        self.params = params or GaitParams()
        self.nominal = nominal_feet(robot)
        self.feet = self.nominal.copy()
        self._liftoff = self.nominal.copy()
        self.phase = 0.0
        self.walking = False
        self.velocity = np.zeros(3)
        """Smoothed (vx, vy, yaw rate) actually being walked."""
        self.placement = np.zeros(2)
        """Extra (x, y) offset of every touchdown, from the balance feedback (m)."""

    def _clamp(self, command: np.ndarray) -> np.ndarray:
        p = self.params
        lim = np.array([p.max_vx_mps, p.max_vy_mps, p.max_yaw_rate_rps])
        v = clip(finite_or_zero(command), -lim, lim)
        return v / max(1.0, self.stride_ratio(v))

    def stride_ratio(self, velocity: np.ndarray) -> float:
        """How far the fastest foot's ground velocity v + ω × p lies out of the ellipse
        (max_vx, max_vy): 1 on its edge. A combined command (walk + sidestep + turn) beyond it
        is scaled down as a whole, keeping its direction and curvature, so that no foot strides
        faster than in a pure walk or sidestep at full speed: that bounds the swing legs' speed."""
        p = self.params
        vx, vy, wz = velocity
        fx = (vx - wz * self.nominal[:, 1]) / max(p.max_vx_mps, 1e-9)
        fy = (vy + wz * self.nominal[:, 0]) / max(p.max_vy_mps, 1e-9)
        return float(np.sqrt(np.max(fx * fx + fy * fy)))

    def swinging(self) -> np.ndarray:
        """Which legs are in the air right now."""
        if not self.walking:
            return np.zeros(4, dtype=bool)
        local = (self.phase - PAIR_OFFSET) % 1.0
        return local < self.params.swing_fraction

    def _touchdown(self, velocity: np.ndarray) -> np.ndarray:
        """Raibert neutral point: half the stance's travel ahead of the nominal foot."""
        vx, vy, wz = velocity
        nx, ny = self.nominal[:, 0], self.nominal[:, 1]
        target = self.nominal.copy()
        half = 0.5 * self.params.stance_s
        target[:, 0] += (vx - wz * ny) * half
        target[:, 1] += (vy + wz * nx) * half
        target[:, :2] += self.placement
        return target

    def _move_feet(self, dt: float, old_phase: float) -> None:
        """One tick of every foot, from ``old_phase`` to ``self.phase``; leg by leg on Python
        floats, which for four legs is several times cheaper than numpy's masked updates."""
        p = self.params
        sf, period = p.swing_fraction, p.period_s
        vx, vy, wz = (float(v) for v in self.velocity)
        touchdown = self._touchdown(self.velocity).tolist()
        nominal = self.nominal.tolist()
        feet = self.feet.tolist()
        liftoff = self._liftoff.tolist()
        swing_s = period * sf
        for i, offset in enumerate(PAIR_OFFSET.tolist()):
            was = (old_phase - offset) % 1.0 < sf
            local = (self.phase - offset) % 1.0
            swinging = local < sf
            x, y, z = feet[i]
            # Ground contact: the foot stays put in the world, so it slides back in the stance
            # frame; a foot lifting off this tick slid until the phase boundary, and leaves
            # from there.
            ground_dt = (dt - local * period if not was else 0.0) if swinging else dt
            if ground_dt > 0:
                x, y = x + (-vx + wz * y) * ground_dt, y + (-vy - wz * x) * ground_dt
            if not swinging:
                z = nominal[i][2]
            elif not was:
                liftoff[i] = [x, y, z]
            nx, ny, nz = nominal[i]
            if swinging:
                s = local / sf
                gx, gy = -vx + wz * ny, -vy - wz * nx
                x = hermite(s, liftoff[i][0], touchdown[i][0], gx, swing_s)
                y = hermite(s, liftoff[i][1], touchdown[i][1], gy, swing_s)
                z = nz + p.step_height_m * 0.5 * (1 - math.cos(2 * math.pi * s))
            elif was:  # landed this tick, at the touchdown point
                tx, ty, _ = touchdown[i]
                x = tx if math.isfinite(tx) else x
                y = ty if math.isfinite(ty) else y
                z = nz
            feet[i] = [x, y, z]
        self.feet = np.array(feet)
        self._liftoff = np.array(liftoff)

    def step(self, dt: float, command: np.ndarray) -> np.ndarray:
        """Advance by dt seconds towards (vx, vy, yaw rate) and return the feet (4, 3)."""
        p = self.params
        target = self._clamp(np.asarray(command, dtype=float))
        max_step = np.array([p.accel_mps2, p.accel_mps2, p.yaw_accel_rps2]) * dt
        self.velocity = _approach(self.velocity, target, max_step)

        if not self.walking:
            if peak(target) <= p.start_threshold:
                self.velocity[:] = 0.0
                return self.feet.copy()
            self.walking, self.phase = True, 0.0
            self._liftoff = self.feet.copy()

        old_phase = self.phase
        self.phase = (self.phase + dt / p.period_s) % 1.0
        self._move_feet(dt, old_phase)

        # Stop between steps: at a half-cycle boundary, with no velocity, once the feet are home.
        crossed_half = (old_phase < 0.5 <= self.phase) or (self.phase < old_phase)
        if crossed_half and peak(target) <= p.start_threshold:
            still = peak(self.velocity) <= p.start_threshold
            home = peak(self.feet - self.nominal) <= p.settle_tol_m
            if still and home:
                self.walking, self.phase = False, 0.0
                self.velocity[:] = 0.0
        return self.feet.copy()
