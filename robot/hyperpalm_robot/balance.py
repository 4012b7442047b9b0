"""Body-attitude feedback for the trot: level the body through the legs, and step under it.

The open-loop trot tips over under harsh commands (sidestep + turn + tilt): on two diagonal feet
the body rolls about the support line and nothing pushes back. With a measured body state (the
sim's ground truth, or an IMU estimator on the robot) two classic terms close the loop:

- **attitude**: the stance legs are asked for the commanded tilt plus a proportional correction
  of the measured roll and pitch error, so the legs push the body back level. No derivative
  term: with the state 10-20 ms old, as on the robot, damping on that lag makes the standing
  body oscillate; the proportional gain sits below where the sim starts to oscillate, with
  room left for servos slower than the sim's (tuning figures in docs/benchmark.md);
- **foot placement** (Raibert): a swing foot lands further out by k·(v_measured − v_walked), in
  the body frame, so a body drifting sideways or forwards is caught by the next step;

and a governor: a body far off its commanded tilt walks slower (down to a stop), since fast
turns and sidesteps are what tip it further.

Pure logic; the service feeds it the latest ``BodyState`` while it is fresh, and nothing
otherwise (the gait then runs open loop).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hyperpalm_robot.small_arrays import clip, clip_scalar, nan_to_zero, peak
from hyperpalm_schemas.rotations import planar_rotation


@dataclass(frozen=True)
class BalanceGains:
    """Gains and limits of the two feedback terms."""

    tilt_kp: float = 0.5
    """Extra tilt commanded per radian of roll/pitch error."""
    tilt_limit_rad: float = 0.12
    """Cap on the attitude correction, each axis."""
    placement_k_s: float = 0.14
    """Foot offset (m) per m/s of body velocity error: sqrt(h / g) for the 0.2 m stance, the
    linear inverted pendulum's capture gain, which catches a drifting body within a step."""
    placement_limit_m: float = 0.05
    """Cap on the foot offset, each axis."""
    trip_after: int = 100
    """Gait ticks in a row with the tilt correction at its cap after which the feedback
    switches itself off (about 1 s at 100 Hz): a loop that cannot level the body in a second is
    most likely wrong-signed (an IMU mounted other than configured), and would tip it."""
    slow_from_rad: float = 0.09
    """Tilt error (either axis) above which the walk is slowed..."""
    stop_at_rad: float = 0.26
    """...linearly, to a standstill at this error."""


@dataclass(frozen=True)
class Measured:
    """What the body state tells the gait: tilt (roll, pitch) and body-frame velocity (vx, vy;
    None when not measured, as from an IMU alone), as measured at ``stamp_ns``."""

    tilt_rad: np.ndarray
    velocity_mps: np.ndarray | None
    stamp_ns: int


def measured_from(
    euler_deg: tuple[float, float, float],
    velocity_world: tuple[float, ...] | None,
    stamp_ns: int,
) -> Measured:
    """Body-frame measurements from a BodyState's Euler angles (deg) and world velocity."""
    roll, pitch, yaw = np.radians(np.asarray(euler_deg, dtype=float))
    if velocity_world is None:
        return Measured(np.array([roll, pitch]), None, stamp_ns)
    body_v = planar_rotation(yaw).T @ np.asarray(velocity_world[:2], dtype=float)
    return Measured(np.array([roll, pitch]), body_v, stamp_ns)


class Balance:
    """The two feedback terms and the governor. Holds their last outputs and the trip state
    (saturated updates in a row, and whether the feedback has switched itself off)."""

    def __init__(self, gains: BalanceGains | None = None) -> None:
        self.gains = gains or BalanceGains()
        self.tilt_correction = np.zeros(2)
        """Roll/pitch added to the commanded body tilt on the last update (rad)."""
        self.placement = np.zeros(2)
        """Foot offset (x, y) in the stance frame on the last update (m)."""
        self.speed_scale = 1.0
        """Fraction of the commanded walking velocity to walk, from the governor."""
        self._saturated = 0
        self.tripped = False
        """Switched off after trip_after saturated updates in a row; stays off until the
        gait restarts (a wrong sign does not fix itself)."""

    def reset(self) -> None:
        """No measurement: no correction."""
        self.tilt_correction[:] = 0.0
        self.placement[:] = 0.0
        self.speed_scale = 1.0

    def update(
        self,
        measured: Measured,
        desired_tilt: np.ndarray,
        walked: np.ndarray,
        legs_follow: bool = True,
    ) -> None:
        """Correct towards ``desired_tilt`` (roll, pitch); ``walked`` is the trot's (vx, vy).

        ``legs_follow``: whether the servos are following the gait right now. A body that is
        sitting, e-stopped or held in the air cannot be levelled, so only a correction stuck
        while the legs follow counts towards switching the feedback off."""
        g = self.gains
        tilt = nan_to_zero(measured.tilt_rad)
        error = np.asarray(desired_tilt, dtype=float) - tilt
        raw = g.tilt_kp * error
        self.tilt_correction = clip(raw, -g.tilt_limit_rad, g.tilt_limit_rad)
        stuck = legs_follow and peak(raw) >= g.tilt_limit_rad
        self._saturated = self._saturated + 1 if stuck else 0
        if self._saturated >= g.trip_after:
            self.tripped = True
        off = peak(error)
        span = max(g.stop_at_rad - g.slow_from_rad, 1e-9)
        self.speed_scale = clip_scalar(1.0 - (off - g.slow_from_rad) / span, 0.0, 1.0)
        if measured.velocity_mps is None:
            self.placement = np.zeros(2)
            return
        slip = nan_to_zero(measured.velocity_mps) - np.asarray(walked, dtype=float)
        self.placement = clip(g.placement_k_s * slip, -g.placement_limit_m, g.placement_limit_m)
