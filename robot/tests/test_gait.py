"""The trot: alternating diagonal pairs, smooth feet, clean start and stop."""

from __future__ import annotations

import numpy as np
import pytest

from hyperpalm_robot.gait import GaitParams, TrotGait
from hyperpalm_robot.kinematics import nominal_feet

DT = 0.01


def run(gait: TrotGait, seconds: float, command: tuple[float, float, float]) -> np.ndarray:
    """Feet (ticks, 4, 3) over ``seconds``."""
    return np.array([gait.step(DT, np.array(command)) for _ in range(round(seconds / DT))])


def test_standing_still_keeps_the_feet_home() -> None:
    gait = TrotGait()
    feet = run(gait, 1.0, (0.0, 0.0, 0.0))
    assert not gait.walking
    np.testing.assert_allclose(feet, np.broadcast_to(nominal_feet(), feet.shape))


def test_diagonal_pairs_alternate_and_lift() -> None:
    gait = TrotGait()
    feet = run(gait, 3.0, (0.15, 0.0, 0.0))
    z0 = nominal_feet()[:, 2]
    lifted = feet[:, :, 2] > z0 + 1e-3
    # fl and rr swing together, fr and rl together, never all four or a side pair.
    np.testing.assert_array_equal(lifted[:, 0], lifted[:, 3])
    np.testing.assert_array_equal(lifted[:, 1], lifted[:, 2])
    assert not np.any(lifted[:, 0] & lifted[:, 1])
    assert lifted[:, 0].any() and lifted[:, 1].any()
    assert np.max(feet[:, :, 2] - z0) > 0.9 * GaitParams().step_height_m


def test_stance_feet_slide_back_at_the_walking_speed() -> None:
    gait = TrotGait()
    run(gait, 3.0, (0.15, 0.0, 0.0))
    before = gait.feet.copy()
    stance = ~gait.swinging()
    gait.step(DT, np.array([0.15, 0.0, 0.0]))
    still_stance = stance & ~gait.swinging()
    dx = (gait.feet[still_stance, 0] - before[still_stance, 0]) / DT
    np.testing.assert_allclose(dx, -0.15, atol=1e-9)


def test_turning_moves_feet_around_the_centre() -> None:
    gait = TrotGait()
    run(gait, 3.0, (0.0, 0.0, 0.8))
    before = gait.feet.copy()
    stance = ~gait.swinging()
    gait.step(DT, np.array([0.0, 0.0, 0.8]))
    keep = stance & ~gait.swinging()
    moved = gait.feet[keep, :2] - before[keep, :2]
    # Ground points rotate clockwise in the body frame when the body turns anticlockwise.
    cross = before[keep, 0] * moved[:, 1] - before[keep, 1] * moved[:, 0]
    assert np.all(cross < 0)


def test_feet_move_smoothly_from_stand_to_walk_and_back() -> None:
    gait = TrotGait()
    feet, lifted = [], []
    for seconds, command in ((0.5, (0.0, 0.0, 0.0)), (3.0, (0.3, 0.1, 0.5)), (3.0, (0, 0, 0))):
        for _ in range(round(seconds / DT)):
            feet.append(gait.step(DT, np.array(command)))
            lifted.append(gait.swinging())
    f, up = np.array(feet), np.array(lifted)
    assert np.linalg.norm(np.diff(f, axis=0), axis=2).max() < 0.01  # < 1 m/s, no teleports
    # Lift-off and touchdown match the ground's speed: the horizontal velocity does not jump
    # (a jump would be v·dt ≈ 3 mm here; the cubic changes < 2 mm per tick).
    accel_xy = np.linalg.norm(np.diff(f[:, :, :2], n=2, axis=0), axis=2)
    events = np.diff(up.astype(int), axis=0) != 0
    assert events.sum() > 20
    assert accel_xy[events[:-1]].max() < 0.002
    assert not gait.walking
    np.testing.assert_allclose(gait.feet, nominal_feet(), atol=GaitParams().settle_tol_m)


def test_walking_speed_ramps_up() -> None:
    gait = TrotGait()
    speeds = [gait.step(DT, np.array([0.3, 0.0, 0.0])) is not None and gait.velocity[0]
              for _ in range(100)]  # fmt: skip
    assert np.all(np.diff(speeds) >= 0)
    assert speeds[0] < 0.05 and speeds[-1] == 0.3


def test_commands_beyond_the_envelope_or_nan_are_clamped() -> None:
    gait = TrotGait()
    run(gait, 2.0, (5.0, -5.0, np.nan))
    p = GaitParams()
    # Each axis clipped to its limit, then the pair scaled into the stride ellipse.
    np.testing.assert_allclose(
        gait.velocity, np.array([p.max_vx_mps, -p.max_vy_mps, 0.0]) / np.sqrt(2)
    )
    assert gait.stride_ratio(gait.velocity) == pytest.approx(1.0)
    assert np.all(np.isfinite(gait.feet))
