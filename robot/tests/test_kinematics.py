"""Leg IK and FK agree; unreachable or invalid targets are clamped, never NaN."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from hyperpalm_robot.description import LEGS, ROBOT, side_sign
from hyperpalm_robot.kinematics import (
    body_fk,
    body_ik,
    leg_fk,
    leg_ik,
    nominal_feet,
    standing_angles,
)
from hyperpalm_schemas.rotations import rpy_to_matrix

LIM = ROBOT.limits
angle = st.floats


@settings(max_examples=300, deadline=None)
@given(
    q0=angle(LIM["hip"].lower_rad, LIM["hip"].upper_rad),
    q1=angle(LIM["upper"].lower_rad, LIM["upper"].upper_rad),
    q2=angle(LIM["lower"].lower_rad, LIM["lower"].upper_rad),
    side=st.sampled_from([1.0, -1.0]),
)
def test_fk_ik_round_trip(q0: float, q1: float, q2: float, side: float) -> None:
    foot = leg_fk(np.array([q0, q1, q2]), side)
    q, ok = leg_ik(foot, side)
    l1, l2 = ROBOT.upper_length_m, ROBOT.lower_length_m
    below_hip = -l1 * np.cos(q1) - l2 * np.cos(q1 + q2)  # in the leg plane
    reach = np.sqrt(l1**2 + l2**2 + 2 * l1 * l2 * np.cos(q2))
    if below_hip < -0.025 and 0.035 < reach < 0.99 * (l1 + l2):
        # The working region (foot below the hip, knee neither locked nor folded): exact.
        assert ok
        np.testing.assert_allclose(q, [q0, q1, q2], atol=1e-7)
    assert np.all(np.isfinite(q))


@settings(max_examples=300, deadline=None)
@given(
    target=st.tuples(*[st.floats(-1.0, 1.0)] * 3),
    side=st.sampled_from([1.0, -1.0]),
)
def test_unreachable_is_clamped_and_finite(target: tuple[float, float, float], side: float) -> None:
    q, _ = leg_ik(np.array(target), side)
    assert np.all(np.isfinite(q))
    for v, joint in zip(q, ("hip", "upper", "lower"), strict=True):
        assert LIM[joint].lower_rad - 1e-12 <= v <= LIM[joint].upper_rad + 1e-12


def test_far_target_reaches_towards_it() -> None:
    q, ok = leg_ik(np.array([0.0, 0.0375, -1.0]), 1.0)
    assert not ok
    foot = leg_fk(q, 1.0)
    # As straight as the knee's limit allows, pointing at the target.
    assert foot[2] < -0.23
    assert abs(foot[0]) < 0.02


def test_nan_target_gives_the_stance() -> None:
    q, ok = leg_ik(np.array([np.nan, 0.0, np.inf]), -1.0)
    assert not ok
    np.testing.assert_allclose(q, standing_angles()[3:6], atol=1e-9)


def test_knee_bends_backward() -> None:
    q = standing_angles()
    assert np.all(q[2::3] < 0) and np.all(q[1::3] > 0)


@settings(max_examples=100, deadline=None)
@given(
    shift=st.tuples(st.floats(-0.04, 0.04), st.floats(-0.03, 0.03), st.floats(-0.05, 0.01)),
    rpy=st.tuples(*[st.floats(-0.2, 0.2)] * 3),
)
def test_body_pose_ik_moves_the_body(
    shift: tuple[float, float, float], rpy: tuple[float, float, float]
) -> None:
    feet = nominal_feet()
    q, ok = body_ik(feet, np.array(shift), np.array(rpy))
    assert ok
    # Feet expressed back in the stance frame through the commanded body pose land where asked.
    rot = rpy_to_matrix(*rpy)
    back = (rot @ body_fk(q).T).T + np.array(shift)
    np.testing.assert_allclose(back, feet, atol=1e-9)


def test_legs_mirror_left_right() -> None:
    q = standing_angles()
    for i, leg in enumerate(LEGS):
        foot = leg_fk(q[3 * i : 3 * i + 3], side_sign(leg))
        assert foot[1] * side_sign(leg) > 0
