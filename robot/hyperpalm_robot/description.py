"""The HyperPalm quadruped: geometry, link lengths, joint limits, masses and servos, in one place.

Everything else (the MJCF, the leg kinematics, the gait's nominal stance) is derived from
``ROBOT``. Units: metres, kilograms, radians, seconds, newton-metres.

Why these numbers (the paper gives only 12 DoF, 5 kg and an envelope of 300 × 175 × 240 mm):

* The envelope is read as length (fore-aft) 300 mm × width 175 mm × standing height 240 mm,
  the usual order for a small quadruped whose body is longer than wide. The body box is
  the full 300 mm long; the legs sit inside its length.
* Width: hip abduction axes at y = ±35 mm, a 37.5 mm abduction link puts each leg plane at
  ±72.5 mm, and 15 mm leg/foot radius gives the outer edge at ±87.5 mm, i.e. 175 mm.
* Height: thigh = shank = 120 mm. Standing with the foot 190 mm below the hip (79 % of full
  extension, knee bent ~75°) leaves good reach for body-height and tilt commands, puts the
  hip at 205 mm, and the 70 mm body's top at 240 mm.
* Mass: 3.2 kg body (battery, computer, four abduction servos), 0.45 kg per leg
  (0.20 kg abduction link carrying the thigh servo, 0.17 kg thigh carrying the knee servo,
  0.08 kg shank) = 5.0 kg.
* Servos: 30 kg·cm class hobby/DC servos (e.g. DS3230-type): 2.9 N·m stall, 7 rad/s no-load
  (0.15 s/60°). In a trot two legs carry 24.5 N each; the knee's moment arm at the nominal
  stance is 73 mm, so it needs ~1.8 N·m static, within stall with margin for dynamics.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from functools import cached_property

from hyperpalm_schemas.robot import JOINT_NAMES, JOINTS_PER_LEG, LEGS


@dataclass(frozen=True)
class JointLimit:
    """A joint's position range in rad."""

    lower_rad: float
    upper_rad: float


@dataclass(frozen=True)
class Servo:
    """A position-controlled servo: torque saturation, speed, stiffness and reflected inertia."""

    stall_torque_nm: float = 2.9
    no_load_speed_rps: float = 7.0
    kp_nm_per_rad: float = 40.0
    """Internal position-loop stiffness; saturates at stall torque beyond ~0.07 rad error."""
    armature_kgm2: float = 0.005
    """Rotor inertia reflected through the ~300:1 gearbox."""
    frictionloss_nm: float = 0.02

    @property
    def back_emf_damping(self) -> float:
        """Viscous term that makes torque fall linearly to zero at no-load speed (DC motor line)."""
        return self.stall_torque_nm / self.no_load_speed_rps


@dataclass(frozen=True)
class Camera:
    """The front-facing camera on the body."""

    position_m: tuple[float, float, float] = (0.155, 0.0, 0.02)
    fovy_deg: float = 70.0
    width_px: int = 320
    height_px: int = 240


@dataclass(frozen=True)
class PoseLimits:
    """How far the body may move from the nominal stance (applied before IK)."""

    x_m: float = 0.05
    y_m: float = 0.04
    z_low_m: float = -0.07
    z_high_m: float = 0.035
    roll_rad: float = 0.35
    pitch_rad: float = 0.35
    yaw_rad: float = 0.35


@dataclass(frozen=True)
class RobotDescription:
    """Everything physical about the robot. Leg order and joint names follow JOINT_NAMES."""

    envelope_m: tuple[float, float, float] = (0.300, 0.175, 0.240)
    """Length (x) × width (y) × standing height (z)."""
    body_size_m: tuple[float, float, float] = (0.300, 0.100, 0.070)
    hip_x_m: float = 0.110
    """Abduction axes sit at x = ±hip_x (front/rear)."""
    hip_y_m: float = 0.035
    """... and y = ±hip_y (left/right)."""
    abduction_offset_m: float = 0.0375
    """Lateral offset from the abduction axis to the leg plane."""
    upper_length_m: float = 0.120
    lower_length_m: float = 0.120
    leg_radius_m: float = 0.015
    foot_radius_m: float = 0.015
    stand_height_m: float = 0.190
    """Vertical distance hip axis -> foot centre in the nominal stance."""
    body_mass_kg: float = 3.2
    hip_link_mass_kg: float = 0.20
    upper_mass_kg: float = 0.17
    lower_mass_kg: float = 0.08
    limits: dict[str, JointLimit] = field(
        hash=False,  # a dict is unhashable; equality still compares it
        default_factory=lambda: {
            "hip": JointLimit(-0.60, 0.60),
            "upper": JointLimit(-1.00, 2.20),
            "lower": JointLimit(-2.70, -0.25),
        },
    )
    """Per joint type; the same for every leg (the knee bends backward: lower < 0)."""
    servo: Servo = field(default_factory=Servo)
    camera: Camera = field(default_factory=Camera)
    pose_limits: PoseLimits = field(default_factory=PoseLimits)
    foot_friction: float = 1.0

    def __hash__(self) -> int:
        return self._hash

    @cached_property
    def _hash(self) -> int:
        """The fields' hash, once: the kinematics cache per robot, and hashing every field on
        each lookup cost more than the leg IK itself."""
        return hash(tuple(getattr(self, f.name) for f in fields(self) if f.hash is not False))

    @property
    def total_mass_kg(self) -> float:
        leg = self.hip_link_mass_kg + self.upper_mass_kg + self.lower_mass_kg
        return self.body_mass_kg + 4 * leg

    @property
    def body_height_m(self) -> float:
        """Height of the body centre above the floor in the nominal stance."""
        return self.stand_height_m + self.foot_radius_m

    def hip_position(self, leg: str) -> tuple[float, float, float]:
        """The abduction axis origin of ``leg`` in the body frame."""
        return (self.hip_x_m * front_sign(leg), self.hip_y_m * side_sign(leg), 0.0)

    def joint_limits(self) -> list[JointLimit]:
        """Limits in JOINT_NAMES order."""
        return [self.limits[name.split("_", 1)[1]] for name in JOINT_NAMES]


def side_sign(leg: str) -> float:
    """+1 for left legs, -1 for right legs."""
    return 1.0 if leg[1] == "l" else -1.0


def front_sign(leg: str) -> float:
    """+1 for front legs, -1 for rear legs."""
    return 1.0 if leg[0] == "f" else -1.0


ROBOT = RobotDescription()
"""The robot this code runs on."""

__all__ = [
    "JOINTS_PER_LEG",
    "JOINT_NAMES",
    "LEGS",
    "ROBOT",
    "Camera",
    "JointLimit",
    "PoseLimits",
    "RobotDescription",
    "Servo",
    "front_sign",
    "side_sign",
]
