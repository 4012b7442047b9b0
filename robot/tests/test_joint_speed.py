"""The gait keeps every joint under 80 % of the servo's no-load speed, so the bridge's rate limit
never has to act on a walking robot."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from hyperpalm_robot.description import ROBOT
from hyperpalm_robot.gait_controller import GaitController

MARGIN_RPS = 0.8 * ROBOT.servo.no_load_speed_rps
DT = 0.01


def _peak_speed(controller: GaitController, velocity: tuple[float, ...], pose: np.ndarray) -> float:
    """Stand at ``pose``, then walk at ``velocity`` for 2 s; the largest joint speed (rad/s)."""
    q_prev = controller.step(DT, np.zeros(3), pose)
    peak = 0.0
    for k in range(220):
        q = controller.step(DT, np.array(velocity), pose if k < 180 else np.zeros(6))
        peak = max(peak, float(np.max(np.abs(q - q_prev))) / DT)
        q_prev = q
    return peak


# BodyCommand's own limits (the widest anyone can send; the gait clamps them further).
VELOCITIES = list(itertools.product((-0.5, 0.5), (-0.5, 0.5), (-2.0, 2.0)))
POSES = [
    np.zeros(6),
    np.array([0.1, 0.1, 0.1, 0.6, 0.6, 0.6]),
    np.array([-0.1, -0.1, -0.1, -0.6, 0.6, -0.6]),
    np.array([0.0, 0.0, 0.1, 0.0, 0.0, 0.0]),
]


@pytest.mark.parametrize("pose", POSES, ids=["neutral", "max", "min-mixed", "high"])
def test_every_joint_stays_under_the_margin_over_the_command_envelope(pose: np.ndarray) -> None:
    for velocity in VELOCITIES:
        c = GaitController()
        for _ in range(60):  # settle into the (clamped) pose first: a pose jump is not the test
            c.step(DT, np.zeros(3), pose)
        assert _peak_speed(c, velocity, pose) <= MARGIN_RPS + 1e-9, velocity


def test_combined_commands_are_scaled_into_the_stride_envelope() -> None:
    c = GaitController()
    for _ in range(300):
        c.step(DT, np.array([0.3, 0.2, 1.0]), np.zeros(6))
    walked = c.gait.velocity
    assert c.gait.stride_ratio(walked) == pytest.approx(1.0, abs=1e-6)
    # Same direction and curvature as asked.
    assert walked / np.linalg.norm(walked) == pytest.approx(
        np.array([0.3, 0.2, 1.0]) / np.linalg.norm([0.3, 0.2, 1.0]), abs=1e-6
    )
    for _ in range(300):
        c.step(DT, np.array([0.3, 0.0, 0.0]), np.zeros(6))
    assert c.gait.velocity == pytest.approx([0.3, 0.0, 0.0])  # a pure walk keeps full speed


def test_walking_keeps_the_legs_off_full_reach() -> None:
    c = GaitController()
    high = np.array([0.0, 0.0, 0.035, 0.0, 0.3, 0.0])
    for _ in range(200):
        c.step(DT, np.zeros(3), high)
    assert c.pose[2] == pytest.approx(0.035)  # standing: the pose as commanded
    for _ in range(200):
        c.step(DT, np.array([0.15, 0.0, 0.0]), high)
    assert c.pose[2] < 0.0 and c.lowered > 0  # walking: lowered so no leg spans > walk_reach_m
    assert c.pose[4] == pytest.approx(0.15)  # tilt capped to walk_tilt_rad while walking
