"""The scalar body IK gives the numpy reference's angles and reach flags, on random poses
(reachable or not, NaN included), to 1e-9 rad."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import reference_kinematics as ref

from hyperpalm_robot.description import ROBOT, RobotDescription
from hyperpalm_robot.kinematics import (
    body_ik,
    body_ik_rolling,
    leg_lengths,
    legs_ik,
    max_leg_length,
    nominal_feet,
)

ROBOTS = [ROBOT, dataclasses.replace(ROBOT, upper_length_m=0.1, abduction_offset_m=0.03)]


def poses(
    rng: np.random.Generator, n: int, spread: float
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Feet, translation and rpy: small offsets from the stance, or far out of reach."""
    out = []
    for _ in range(n):
        feet = nominal_feet() + rng.normal(0, spread, (4, 3))
        t = rng.normal(0, spread, 3)
        rpy = rng.normal(0, 4 * spread, 3)
        out.append((feet, t, rpy))
    return out


@pytest.mark.parametrize("robot", ROBOTS, ids=["default", "short-thigh"])
@pytest.mark.parametrize("spread", [0.01, 0.05, 0.3])
def test_body_ik_matches_the_reference(robot: RobotDescription, spread: float) -> None:
    rng = np.random.default_rng(int(spread * 1000))
    reached = 0
    for feet, t, rpy in poses(rng, 300, spread):
        q, ok = body_ik(feet, t, rpy, robot)
        q_ref, ok_ref = ref.body_ik(feet, t, rpy, robot)
        np.testing.assert_allclose(q, q_ref, atol=1e-9, rtol=0)
        assert ok == ok_ref
        q, ok = body_ik_rolling(feet, t, rpy, robot)
        q_ref, ok_ref = ref.body_ik_rolling(feet, t, rpy, robot)
        np.testing.assert_allclose(q, q_ref, atol=1e-9, rtol=0)
        assert ok == ok_ref
        reached += ok
        spans = leg_lengths(feet, t, rpy, robot)
        np.testing.assert_allclose(spans, ref.leg_lengths(feet, t, rpy, robot), atol=1e-12)
        assert max_leg_length(feet, t, rpy, robot) == pytest.approx(spans.max(), abs=1e-15)
    if spread == 0.01:
        assert reached > 250  # the working region was covered, not just the clamps


def test_legs_ik_matches_the_reference_on_odd_targets() -> None:
    rng = np.random.default_rng(5)
    feet = rng.normal(0, 0.15, (400, 3))
    feet[::7] = np.nan
    feet[3::11, 1] = np.inf
    feet[5::13] = 0.0  # on the abduction axis
    feet[6::17, 1:] = 0.0375, 0.0  # at the leg plane's origin: no reach at all
    sides = rng.choice([-1.0, 1.0], 400)
    q, ok = legs_ik(feet, sides)
    q_ref, ok_ref = ref.legs_ik(feet, sides)
    assert np.all(np.isfinite(q))
    np.testing.assert_allclose(q, q_ref, atol=1e-9, rtol=0)
    np.testing.assert_array_equal(ok, ok_ref)
