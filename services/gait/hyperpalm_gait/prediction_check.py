"""The command preview's body path against the MuJoCo sim under this gait service (tests and
benchmarks; needs the robot ``sim`` extra)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hyperpalm_gait.simloop import SimLoop
from hyperpalm_robot.prediction import BodyPredictor
from hyperpalm_schemas.rotations import planar_rotation

COMMANDS: tuple[tuple[str, dict[str, float]], ...] = (
    ("walk 0.2", {"vx_mps": 0.2}),
    ("back 0.15", {"vx_mps": -0.15}),
    ("side 0.15", {"vy_mps": 0.15}),
    ("turn 0.8", {"yaw_rate_rps": 0.8}),
    ("arc 0.2 + turn 0.5", {"vx_mps": 0.2, "yaw_rate_rps": 0.5}),
    ("pitch 0.2, z -0.03", {"pitch_rad": 0.2, "z_m": -0.03}),
    ("roll -0.2, yaw 0.25", {"roll_rad": -0.2, "yaw_rad": 0.25}),
    ("walk 0.2 + roll 0.25, z +0.03", {"vx_mps": 0.2, "roll_rad": 0.25, "z_m": 0.03}),
)
"""Walks, a sidestep, turns, an arc and body poses, each held from a standing start."""
POSITION_MM = 35.0
"""The stated tolerance over 1.5 s: the sim walks 5-10 % off the commanded speed (feet slip,
the balance feedback steps under the body), about 20 mm of a 270 mm walk; the prediction has
no physics."""
ANGLE_DEG = 9.0
"""The trot rocks the body by a few degrees each step, which the prediction leaves out."""
_POSE = ("x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad")
_VEL = ("vx_mps", "vy_mps", "yaw_rate_rps")


@dataclass(frozen=True)
class PathGap:
    """Predicted vs measured body over the horizon, in the start's heading frame."""

    name: str
    position_mm: float
    """Worst distance between the predicted and the measured body position."""
    angle_deg: float
    """Worst difference in roll, pitch or heading."""
    travel_mm: float
    """How far the predicted body moved: the scale of the gap."""


def compare(name: str, fields: dict[str, float], horizon_s: float = 1.5) -> PathGap:
    """Hold ``fields`` (BodyCommand fields) for ``horizon_s`` on a standing sim robot and on
    the predictor, and measure the gap between the two body paths."""
    loop = SimLoop()
    loop.run(1.0, stop=True)
    p0, r0 = loop.sim.body_position(), loop.sim.body_rpy()
    start = len(loop.trace.t)
    loop.run(horizon_s, ttl_ms=500, **fields)
    _, pos, rpy = loop.trace.arrays()
    pos, rpy = pos[start - 1 :], rpy[start - 1 :]
    velocity = np.array([fields.get(k, 0.0) for k in _VEL])
    pose = np.array([fields.get(k, 0.0) for k in _POSE])
    path = BodyPredictor().predict(velocity, pose, horizon_s, dt=0.01)
    return path_gap(name, path.position, path.rpy, pos, rpy, p0, r0)


def path_gap(
    name: str,
    predicted: np.ndarray,
    predicted_rpy: np.ndarray,
    pos: np.ndarray,
    rpy: np.ndarray,
    p0: np.ndarray,
    r0: np.ndarray,
) -> PathGap:
    """A predicted path (positions and roll, pitch, heading change, in the start's heading
    frame) against the sim body's world ``pos`` and ``rpy`` at the same times, starting from
    the body at ``p0``, ``r0``."""
    xy = (pos[:, :2] - p0[:2]) @ planar_rotation(-r0[2]).T
    n = min(len(predicted), len(pos))
    d_xy = predicted[:n, :2] - xy[:n]
    d_z = (predicted[:n, 2] - predicted[0, 2]) - (pos[:n, 2] - p0[2])
    gap = np.sqrt(np.sum(d_xy**2, axis=1) + d_z**2)
    measured = rpy[:n] - np.array([0.0, 0.0, r0[2]])
    d_ang = np.abs(np.angle(np.exp(1j * (predicted_rpy[:n] - measured))))
    travel = float(np.linalg.norm(predicted[n - 1] - predicted[0]))
    return PathGap(name, float(gap.max() * 1e3), float(np.degrees(d_ang.max())), travel * 1e3)
