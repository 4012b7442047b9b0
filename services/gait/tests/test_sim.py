"""The gait closed around the MuJoCo robot: walking, turning, body-pose tracking, and staying up
under harsh commands."""

from __future__ import annotations

import os

import numpy as np
import pytest

# The GL backend is fixed when mujoco is first imported: headless EGL, before any import.
os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")

from hyperpalm_gait.settings import GaitSettings
from hyperpalm_gait.simloop import SimLoop, survive_harsh_commands, track_poses

pytestmark = pytest.mark.slow
MAX_TILT_DEG = 4.0


def walk(**command: float) -> tuple[SimLoop, np.ndarray, np.ndarray, np.ndarray]:
    loop = SimLoop()
    loop.run(1.0)
    loop.run(10.0, **command)
    t, p, r = loop.trace.arrays()
    walking = t > 1.0
    return loop, t[walking], p[walking], r[walking]


def steady(t: np.ndarray, ramp_s: float = 2.0) -> np.ndarray:
    return t >= t[0] + ramp_s


def test_walks_forward_at_the_commanded_speed() -> None:
    loop, t, p, r = walk(vx_mps=0.15)
    s = steady(t)
    speed = (p[s][-1, 0] - p[s][0, 0]) / (t[s][-1] - t[s][0])
    assert speed == pytest.approx(0.15, rel=0.2)
    assert not loop.fallen()
    assert np.degrees(np.abs(r[:, :2])).max() < MAX_TILT_DEG
    assert abs(p[-1, 1] - p[0, 1]) < 0.1  # walks straight-ish: < 10 cm sideways over 1.5 m


def test_turns_in_place() -> None:
    loop, t, p, r = walk(yaw_rate_rps=0.5)
    s = steady(t)
    yaw = np.unwrap(r[s][:, 2])
    rate = (yaw[-1] - yaw[0]) / (t[s][-1] - t[s][0])
    assert rate == pytest.approx(0.5, rel=0.2)
    assert np.linalg.norm(p[-1, :2] - p[0, :2]) < 0.1
    assert not loop.fallen()
    assert np.degrees(np.abs(r[:, :2])).max() < MAX_TILT_DEG


def test_body_pose_tracks_tilts_and_shifts() -> None:
    rows = track_poses(SimLoop())
    assert len(rows) >= 10
    for row in rows:
        assert row.rotation_deg < 2.0, row.name
        assert row.translation_mm < 15.0, row.name


@pytest.mark.parametrize("seed", [101, 102, 103])
def test_stays_up_under_harsh_random_commands(seed: int) -> None:
    # Full-envelope walk + sidestep + turn + tilt, a new draw every 2 s: the open-loop trot
    # fell in 14 of 16 of these seeds (services/gait/bench/stress.py).
    fell_at, max_tilt_deg = survive_harsh_commands(seed, 30.0, GaitSettings(commander="test"))
    assert fell_at is None
    assert max_tilt_deg < 20.0


@pytest.mark.parametrize("state_delay_ticks", [1, 3])
def test_a_stop_after_a_walk_ends_the_trot_and_the_legs_come_to_rest(
    state_delay_ticks: int,
) -> None:
    # The body state reaches the gait 10-20 ms late on the robot; up to 30 ms the balance
    # loop must settle, not oscillate.
    loop = SimLoop(state_delay_ticks=state_delay_ticks)
    sent: list[np.ndarray] = []
    set_targets = loop.sim.set_targets

    def record(q: np.ndarray) -> None:
        sent.append(np.array(q))
        set_targets(q)

    loop.sim.set_targets = record
    loop.run(1.0, stop=True)
    loop.run(3.0, vx_mps=0.2, vy_mps=0.05, yaw_rate_rps=0.3, roll_rad=0.1)
    assert loop.service.controller.walking
    loop.run(3.0, stop=True)
    assert not loop.service.controller.walking, "the body's sway must not keep it stepping"
    last_second = np.array(sent[-100:])
    assert np.abs(np.diff(last_second, axis=0)).max() < 1e-3  # rad per tick: at rest
