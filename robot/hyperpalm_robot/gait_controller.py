"""From a walking velocity and a body pose to 12 joint angles: pose limits and smoothing, the
trot, then closed-form IK. Pure logic; the service feeds it time and commands.
"""

from __future__ import annotations

import numpy as np

from hyperpalm_robot.balance import Balance, Measured
from hyperpalm_robot.description import ROBOT, RobotDescription
from hyperpalm_robot.gait import GaitParams, TrotGait
from hyperpalm_robot.kinematics import (
    body_ik_rolling,
    leg_lengths,
    max_span_at_height,
    standing_angles,
)
from hyperpalm_robot.small_arrays import clip, clip_scalar, finite_or_zero, nan_to_zero, peak

WALK_REACH_M = 0.205
"""While walking, the body is lowered until no leg spans more than this (m), clear of the
legs' full reach (0.24 m), where the knee's speed blows up. The gait settings' default."""


def clamp_pose(pose: np.ndarray, robot: RobotDescription = ROBOT) -> np.ndarray:
    """Clip a 6-vector pose to the robot's pose limits; NaN becomes neutral."""
    lim = robot.pose_limits
    low = np.array([-lim.x_m, -lim.y_m, lim.z_low_m, -lim.roll_rad, -lim.pitch_rad, -lim.yaw_rad])
    high = np.array([lim.x_m, lim.y_m, lim.z_high_m, lim.roll_rad, lim.pitch_rad, lim.yaw_rad])
    return clip(finite_or_zero(pose), low, high)


class GaitController:
    """Keeps the smoothed body pose and the trot; ``step`` returns joint targets (12,)."""

    def __init__(
        self,
        params: GaitParams | None = None,
        robot: RobotDescription = ROBOT,
        pose_rate_mps: float = 0.15,
        pose_rate_rps: float = 1.0,
        walk_reach_m: float = WALK_REACH_M,
        speed_fraction: float = 0.8,
        walk_tilt_rad: float = 0.15,
        balance: Balance | None = None,
    ) -> None:
        self.robot = robot
        self.gait = TrotGait(params, robot)
        self.pose = np.zeros(6)
        self.set_rates(pose_rate_mps, pose_rate_rps)
        self.walk_reach_m = walk_reach_m
        self.walk_tilt_rad = walk_tilt_rad
        self.max_joint_speed_rps = speed_fraction * robot.servo.no_load_speed_rps
        self.balance = balance
        """Body-attitude feedback, used on ticks that bring a measurement; None: open loop."""
        self._q: np.ndarray | None = None
        self.unreachable = 0
        """Ticks on which some foot target was clamped to the workspace."""
        self.speed_limited = 0
        """Ticks on which a joint would have moved faster than max_joint_speed_rps."""
        self.lowered = 0
        """Ticks on which the body was lowered to keep walking legs off full reach."""
        self.balanced = 0
        """Ticks steered by a fresh body state (the rest ran open loop)."""
        self.slowed = 0
        """Ticks on which the balance governor slowed the walk."""
        self._stand_from: np.ndarray | None = None
        self._stand_s = 0.0
        self._stand_t = 0.0

    def set_rates(self, pose_rate_mps: float, pose_rate_rps: float) -> None:
        """The body pose's slews: shifts in m/s, tilts in rad/s."""
        self._rate = np.array([pose_rate_mps] * 3 + [pose_rate_rps] * 3)

    def begin_stand(self, q_from: np.ndarray | None, duration_s: float) -> None:
        """Start over standing still: from the joints as measured (``q_from``) into the
        stance over ``duration_s``, so a restarted gait never jumps to where its last run left
        off. None (no read-back): from the stance itself."""
        self.gait = TrotGait(self.gait.params, self.robot)
        self.pose = np.zeros(6)
        if self.balance is not None:
            self.balance.reset()
        self._q = None if q_from is None else np.array(q_from, dtype=float)
        near = self._q is not None and np.max(np.abs(self._q - standing_angles(self.robot))) < 0.05
        # Already standing (a gait restarted while the bridge held its last pose): no blend.
        self._stand_from = self._q.copy() if self._q is not None and not near else None
        self._stand_s, self._stand_t = max(duration_s, 1e-3), 0.0

    @property
    def last_targets(self) -> np.ndarray | None:
        """The joint targets of the last step, if any."""
        return None if self._q is None else self._q.copy()

    @property
    def standing_up(self) -> bool:
        return self._stand_from is not None

    @property
    def walking(self) -> bool:
        return self.gait.walking

    def step(
        self,
        dt: float,
        velocity: np.ndarray,
        pose: np.ndarray,
        measured: Measured | None = None,
        legs_follow: bool = True,
    ) -> np.ndarray:
        """Advance dt seconds towards ``velocity`` (vx, vy, yaw rate) and ``pose`` (6,).

        ``measured`` is the body's current tilt and velocity if known; without it (or without
        a Balance) the legs run open loop."""
        dt = clip_scalar(float(dt), 0.0, 0.1)
        feet, rpy = self.advance(dt, velocity, pose, measured, legs_follow)
        q, ok = body_ik_rolling(feet, self.pose[:3], rpy, self.robot)
        if not ok:
            self.unreachable += 1
        if self._stand_from is not None:
            self._stand_t += dt
            s = min(1.0, self._stand_t / self._stand_s)
            q = self._stand_from + (3 * s * s - 2 * s * s * s) * (q - self._stand_from)
            if s >= 1.0:
                self._stand_from = None
        if self._q is not None:
            # Backstop for what the design does not cover (pose slews stacked on a fast step):
            # the servo-speed margin holds on every tick, so the bridge's rate limit never acts.
            step = self.max_joint_speed_rps * dt
            if peak(q - self._q) > step:
                self.speed_limited += 1
                q = self._q + clip(q - self._q, -step, step)
        self._q = q
        return q

    def advance(
        self,
        dt: float,
        velocity: np.ndarray,
        pose: np.ndarray,
        measured: Measured | None = None,
        legs_follow: bool = True,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The body's part of ``step`` without the IK: slew the pose and walk the trot; the
        feet (4, 3) in the stance frame and the body orientation for the IK. The command
        preview runs this alone, so its body path is the robot's."""
        dt = clip_scalar(float(dt), 0.0, 0.1)
        target = clamp_pose(np.asarray(pose, dtype=float), self.robot)
        velocity = nan_to_zero(np.asarray(velocity, dtype=float))
        if self._stand_from is not None:  # standing up: nothing moves but the blend
            target, velocity = np.zeros(6), np.zeros(3)
        if self.gait.walking or peak(velocity) > self.gait.params.start_threshold:
            # On two diagonal feet a steep tilt carries the body's weight off the support line.
            target[3:5] = clip(target[3:5], -self.walk_tilt_rad, self.walk_tilt_rad)
            target = self._within_walk_reach(target)
        self.pose += clip(target - self.pose, -self._rate * dt, self._rate * dt)
        moving = peak(velocity) > self.gait.params.start_threshold
        rpy = self._balanced(measured, moving, legs_follow)
        scale = self._crouch_scale() * (self.balance.speed_scale if self.balance else 1.0)
        return self.gait.step(dt, velocity * scale), rpy

    def _balanced(self, measured: Measured | None, moving: bool, legs_follow: bool) -> np.ndarray:
        """The body orientation for the IK, corrected by the balance feedback; it also sets
        the trot's foot placement while a walk is commanded. Not when stopping: the feet must
        come home for the trot to end, and a standing body's sway would keep it stepping."""
        rpy = self.pose[3:].copy()
        if self.balance is None or measured is None or self.balance.tripped:
            if self.balance is not None:
                self.balance.reset()
            self.gait.placement = np.zeros(2)
            return rpy
        self.balance.update(measured, self.pose[3:5], self.gait.velocity[:2], legs_follow)
        self.balanced += 1
        self.slowed += self.balance.speed_scale < 1.0
        rpy[:2] += self.balance.tilt_correction
        place = self.gait.walking and moving
        self.gait.placement = self.balance.placement.copy() if place else np.zeros(2)
        return rpy

    def _crouch_scale(self) -> float:
        """Slow the walk in proportion to the shortest leg span below the nominal stance.

        A short leg must swing its hip faster for the same stride (foot speed / span), so a
        crouched or tilted body walks slower, keeping hip and knee speeds those of the stance.
        """
        feet = self.gait.nominal
        span = float(np.min(leg_lengths(feet, self.pose[:3], self.pose[3:], self.robot)))
        return min(1.0, span / self.robot.stand_height_m)

    def _within_walk_reach(self, pose: np.ndarray) -> np.ndarray:
        """Lower the body until no leg spans more than walk_reach_m at its nominal foot.

        Near full reach the knee must turn fast for a small lift (a swing from a tilted, raised
        body asked for 20 rad/s), and the leg has no travel left to absorb a step.
        """
        span = max_span_at_height(self.gait.nominal, pose[:3], pose[3:], self.robot)
        if span(float(pose[2])) <= self.walk_reach_m:
            return pose
        low, high = self.robot.pose_limits.z_low_m, float(pose[2])
        for _ in range(12):  # bisection to ~0.03 mm
            mid = 0.5 * (low + high)
            if span(mid) <= self.walk_reach_m:
                low = mid
            else:
                high = mid
        out = pose.copy()
        out[2] = low
        self.lowered += 1
        return out
