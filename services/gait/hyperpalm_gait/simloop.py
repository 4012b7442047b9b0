"""The gait service closed around the MuJoCo model, in one process and faster than real time.

For tests and benchmarks: a MemoryBus carries the body commands in and the joint targets out,
exactly as on the robot, but nothing waits for the wall clock. Needs the robot ``sim`` extra.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hyperpalm_gait.service import GaitService
from hyperpalm_gait.settings import GaitSettings
from hyperpalm_runtime.bus import MemoryBus
from hyperpalm_schemas import (
    BodyCommand,
    BodyState,
    Header,
    JointStates,
    SafetyLayer,
    SafetyState,
    keys,
)


@dataclass
class Trace:
    """What the simulated body did, one row per gait tick."""

    t: list[float] = field(default_factory=list)
    position: list[np.ndarray] = field(default_factory=list)
    rpy: list[np.ndarray] = field(default_factory=list)

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return np.array(self.t), np.array(self.position), np.array(self.rpy)


class SimLoop:
    """Gait service + RobotSim, ticked together at the gait's rate."""

    def __init__(self, settings: GaitSettings | None = None, state_delay_ticks: int = 1) -> None:
        """``state_delay_ticks``: how many ticks older than the newest the body state the gait
        sees is. On the robot the bridge and the gait tick at 100 Hz out of phase, and the
        state crosses the bus, so the state at a gait tick is 10-20 ms old: one tick more than
        this loop's own ordering gives (the state from the end of the last step)."""
        from collections import deque

        from hyperpalm_robot.sim import RobotSim

        self.bus = MemoryBus()
        self.service = GaitService(self.bus, settings or GaitSettings(commander="simloop"))
        self.sim = RobotSim()
        self._targets = self.bus.latest(keys.JOINT_TARGETS)
        self.period_s = 1.0 / float(self.service.rate_hz or 100.0)
        self.now_ns = 1_000_000_000
        self._seq = 0
        self.trace = Trace()
        self._states: deque[BodyState] = deque(maxlen=state_delay_ticks + 1)
        self._start_up()

    def _start_up(self) -> None:
        """What the servo bridge and the operator do before the first command: the bridge says
        it follows this gait, the joints are measured, and a stop arms the gait."""
        self.bus.publish(
            keys.SAFETY_STATE,
            SafetyState(
                header=Header(source="sim", seq=0, stamp_ns=self.now_ns),
                estopped=False,
                torque_enabled=True,
                layer=SafetyLayer.NONE,
                lease_holder=self.service.commander,
            ),
        )
        self.publish_joint_states()
        start_ns = self.now_ns - round(self.period_s * 1e9)
        self.command(stop=True, stamp_ns=start_ns)
        self.service.tick(start_ns)
        self._targets.take()
        self.bus.sent.clear()

    def publish_joint_states(self) -> None:
        self._seq += 1
        self.bus.publish(
            keys.JOINT_STATES,
            JointStates(
                header=Header(source="sim", seq=self._seq, stamp_ns=self.now_ns),
                positions_rad=[float(v) for v in self.sim.joint_positions()],
                velocities_rps=[float(v) for v in self.sim.joint_velocities()],
                efforts_nm=[0.0] * 12,
                torque_enabled=True,
            ),
        )

    def command(self, ttl_ms: int = 500, stamp_ns: int | None = None, **fields: Any) -> None:
        """Publish a body command, as the modes service would."""
        self._seq += 1
        stamp = self.now_ns if stamp_ns is None else stamp_ns
        header = Header(source="test", seq=self._seq, stamp_ns=stamp)
        self.bus.publish(keys.BODY_COMMAND, BodyCommand(header=header, ttl_ms=ttl_ms, **fields))

    def publish_body_state(self) -> None:
        """The sim's body state, as the servo bridge's sim driver publishes it every tick."""
        self._seq += 1
        p, q, v = self.sim.body_position(), self.sim.body_quaternion(), self.sim.body_velocity()
        roll, pitch, yaw = np.degrees(self.sim.body_rpy())
        self._states.append(
            BodyState(
                header=Header(source="sim", seq=self._seq, stamp_ns=self.now_ns),
                position_m=(float(p[0]), float(p[1]), float(p[2])),
                quaternion_wxyz=(float(q[0]), float(q[1]), float(q[2]), float(q[3])),
                euler_deg=(float(roll), float(pitch), float(yaw)),
                velocity_mps=(float(v[0]), float(v[1]), float(v[2])),
            )
        )
        self.bus.publish(keys.BODY_STATE, self._states[0])

    def run(self, seconds: float, **command: Any) -> None:
        """Run ``seconds`` of simulated time, repeating ``command`` every tick if given."""
        for _ in range(round(seconds / self.period_s)):
            if command:
                self.command(**command)
            self.publish_body_state()
            self.service.tick(self.now_ns)
            targets = self._targets.take()
            if targets is not None:
                self.sim.set_targets(np.array(targets.positions_rad))
            self.sim.advance(self.period_s)
            self.now_ns += round(self.period_s * 1e9)
            self.trace.t.append(self.sim.time_s)
            self.trace.position.append(self.sim.body_position())
            self.trace.rpy.append(self.sim.body_rpy())
            self.bus.sent.clear()  # the MemoryBus keeps every payload; long runs need none

    def fallen(self) -> bool:
        rpy = self.sim.body_rpy()
        return bool(self.sim.body_position()[2] < 0.08 or np.max(np.abs(rpy[:2])) > 0.8)


def harsh_command(rng: np.random.Generator) -> dict[str, Any]:
    """A random body command from the whole envelope, a stop one time in five: the stress
    that tipped the open-loop trot (vx ±0.3, vy ±0.2, turn ±1, tilts ±0.3 rad, z ±0.05 m)."""
    if rng.random() < 0.2:
        return {"stop": True}
    return {
        "vx_mps": float(rng.uniform(-0.3, 0.3)),
        "vy_mps": float(rng.uniform(-0.2, 0.2)),
        "yaw_rate_rps": float(rng.uniform(-1.0, 1.0)),
        "roll_rad": float(rng.uniform(-0.3, 0.3)),
        "pitch_rad": float(rng.uniform(-0.3, 0.3)),
        "yaw_rad": float(rng.uniform(-0.3, 0.3)),
        "z_m": float(rng.uniform(-0.05, 0.05)),
    }


def survive_harsh_commands(
    seed: int,
    seconds: float,
    settings: GaitSettings | None = None,
    hold_s: float = 2.0,
    state_delay_ticks: int = 1,
) -> tuple[float | None, float]:
    """Drive a new SimLoop with a harsh command every ``hold_s``; (fell at s or None, max
    roll/pitch in degrees). Stops at a fall."""
    rng = np.random.default_rng(seed)
    loop = SimLoop(settings, state_delay_ticks)
    loop.run(1.0, stop=True)
    fell_at = None
    for i in range(round(seconds / hold_s)):
        loop.run(hold_s, **harsh_command(rng))
        if loop.fallen():
            fell_at = hold_s * (i + 1)
            break
    _, _, rpy = loop.trace.arrays()
    return fell_at, float(np.degrees(np.abs(rpy[:, :2]).max()))


POSE_SEQUENCE: tuple[tuple[str, dict[str, float]], ...] = (
    ("roll +0.2", {"roll_rad": 0.2}),
    ("roll -0.2", {"roll_rad": -0.2}),
    ("pitch +0.2", {"pitch_rad": 0.2}),
    ("pitch -0.2", {"pitch_rad": -0.2}),
    ("yaw +0.25", {"yaw_rad": 0.25}),
    ("yaw -0.25", {"yaw_rad": -0.25}),
    ("x +0.03", {"x_m": 0.03}),
    ("y -0.03", {"y_m": -0.03}),
    ("z -0.05", {"z_m": -0.05}),
    ("z +0.02", {"z_m": 0.02}),
    ("tilt+shift", {"roll_rad": 0.1, "pitch_rad": -0.1, "x_m": -0.02, "z_m": -0.02}),
)
"""The commanded tilt and shift sequence for the body-pose tracking figure."""

_AXES = ("x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad")


@dataclass(frozen=True)
class PoseError:
    """Steady-state body pose error for one commanded pose."""

    name: str
    commanded: np.ndarray
    measured: np.ndarray

    @property
    def translation_mm(self) -> float:
        return float(np.linalg.norm(self.measured[:3] - self.commanded[:3]) * 1e3)

    @property
    def rotation_deg(self) -> float:
        return float(np.degrees(np.max(np.abs(self.measured[3:] - self.commanded[3:]))))


def track_poses(loop: SimLoop, hold_s: float = 1.5, settle_s: float = 1.0) -> list[PoseError]:
    """Command each pose of POSE_SEQUENCE, and measure the body against the neutral stance."""
    loop.run(1.0, stop=True)

    def measure() -> np.ndarray:
        t, p, r = loop.trace.arrays()
        recent = t > t[-1] - (hold_s - settle_s)
        return np.concatenate([p[recent].mean(axis=0), r[recent].mean(axis=0)])

    rows = []
    for name, fields in POSE_SEQUENCE:
        # Relative to the neutral stance just before, so earlier foot slip does not add up.
        loop.run(hold_s, stop=True)
        neutral = measure()
        loop.run(hold_s, stop=True, **fields)
        commanded = np.array([fields.get(a, 0.0) for a in _AXES])
        rows.append(PoseError(name, commanded, measure() - neutral))
    return rows
