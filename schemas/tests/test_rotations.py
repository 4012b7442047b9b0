"""The one rotation module: round trips, and agreement with independent statements of the
convention (axis compositions, the quaternion sandwich, the closed-form Euler angles of a
quaternion), so a convention bug shows."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from hyperpalm_schemas.rotations import (
    axis_angle_to_quat,
    axis_rotation,
    geodesic_deg,
    matrix_to_quat,
    matrix_to_rotvec,
    matrix_to_rpy,
    planar_rotation,
    quat_multiply,
    quat_to_matrix,
    quat_to_rpy,
    rotvec_to_matrix,
    rpy_to_matrix,
    rpy_to_quat,
)

EX, EY, EZ = np.eye(3)

component = st.floats(-1.0, 1.0, allow_nan=False)
quaternions = (
    st.tuples(component, component, component, component)
    .filter(lambda q: math.fsum(c * c for c in q) > 0.01)
    .map(lambda q: np.array(q) / np.linalg.norm(q))
)
# Pitch short of ±90°, where roll and yaw become one angle and cannot round-trip.
angles = st.tuples(
    st.floats(-math.pi + 1e-6, math.pi - 1e-6),
    st.floats(-math.pi / 2 + 1e-3, math.pi / 2 - 1e-3),
    st.floats(-math.pi + 1e-6, math.pi - 1e-6),
)
axes = st.tuples(component, component, component).filter(
    lambda a: math.fsum(c * c for c in a) > 0.01
)


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    return rotvec_to_matrix(rng.normal(size=3))


def sandwich(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """v rotated by q as q ⊗ (0, v) ⊗ q*: the definition a rotation matrix must agree with."""
    conj = np.array([q[0], -q[1], -q[2], -q[3]])
    return quat_multiply(quat_multiply(q, [0.0, *v]), conj)[1:]


def closed_form_rpy(q: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw straight from (w, x, y, z): the formula of the aerospace Z-Y-X angles."""
    w, x, y, z = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.array([roll, pitch, yaw])


def gimbal_locked(q: np.ndarray) -> bool:
    """Pitch within 0.1° of ±90°, where roll and yaw become one angle (any split is right,
    and rounding picks one), so Euler angles neither round-trip nor match another formula."""
    return abs(2 * (q[0] * q[2] - q[3] * q[1])) > math.cos(math.radians(0.1))


def test_quaternion_round_trip() -> None:
    rng = np.random.default_rng(0)
    for _ in range(50):
        r = random_rotation(rng)
        q = matrix_to_quat(r)
        assert abs(np.linalg.norm(q) - 1) < 1e-9 and q[0] >= 0
        assert geodesic_deg(quat_to_matrix(q), r) < 1e-4


def test_euler_matches_composition() -> None:
    r = (
        axis_rotation(2, np.radians(20))
        @ axis_rotation(1, np.radians(-10))
        @ axis_rotation(0, np.radians(5))
    )
    assert np.allclose(np.degrees(matrix_to_rpy(r)), [5, -10, 20])


def test_positive_angles_turn_right_handed() -> None:
    # +roll tips y towards z, +pitch tips z towards x, +yaw turns x towards y.
    np.testing.assert_allclose(rpy_to_matrix(math.pi / 2, 0, 0) @ EY, EZ, atol=1e-12)
    np.testing.assert_allclose(rpy_to_matrix(0, math.pi / 2, 0) @ EZ, EX, atol=1e-12)
    np.testing.assert_allclose(rpy_to_matrix(0, 0, math.pi / 2) @ EX, EY, atol=1e-12)
    np.testing.assert_allclose(planar_rotation(math.pi / 2) @ [1.0, 0.0], [0.0, 1.0], atol=1e-12)


def test_a_quaternion_about_x_is_a_roll() -> None:
    # What an IMU or MuJoCo reports for a body rolled by 30°.
    q = axis_angle_to_quat((1.0, 0.0, 0.0), math.radians(30))
    np.testing.assert_allclose(np.degrees(quat_to_rpy(q)), [30.0, 0.0, 0.0], atol=1e-9)


@settings(max_examples=300, deadline=None)
@given(q=quaternions)
def test_matrix_of_a_quaternion_is_a_rotation_and_round_trips(q: np.ndarray) -> None:
    r = quat_to_matrix(q)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-9)
    assert np.linalg.det(r) > 0
    back = matrix_to_quat(r)
    assert back[0] >= 0
    # q and -q are one rotation; with w = 0 either may come back.
    assert np.allclose(back, q, atol=1e-7) or np.allclose(back, -q, atol=1e-7)


@settings(max_examples=300, deadline=None)
@given(q=quaternions, v=st.tuples(component, component, component))
def test_matrix_of_a_quaternion_rotates_like_the_quaternion(
    q: np.ndarray, v: tuple[float, float, float]
) -> None:
    vec = np.array(v)
    np.testing.assert_allclose(quat_to_matrix(q) @ vec, sandwich(q, vec), atol=1e-9)


@settings(max_examples=300, deadline=None)
@given(rpy=angles)
def test_euler_angles_round_trip_through_matrix_and_quaternion(
    rpy: tuple[float, float, float],
) -> None:
    r = rpy_to_matrix(*rpy)
    np.testing.assert_allclose(matrix_to_rpy(r), rpy, atol=1e-6)
    np.testing.assert_allclose(quat_to_rpy(rpy_to_quat(*rpy)), rpy, atol=1e-6)
    composed = axis_rotation(2, rpy[2]) @ axis_rotation(1, rpy[1]) @ axis_rotation(0, rpy[0])
    np.testing.assert_allclose(r, composed, atol=1e-12)


@settings(max_examples=300, deadline=None)
@given(q=quaternions)
def test_euler_of_a_quaternion_matches_the_closed_form(q: np.ndarray) -> None:
    got, want = quat_to_rpy(q), closed_form_rpy(q)
    assert abs(got[1] - want[1]) < 1e-6
    assume(not gimbal_locked(q))
    np.testing.assert_allclose(got, want, atol=1e-6)


@settings(max_examples=300, deadline=None)
@given(q=quaternions)
def test_euler_angles_of_a_quaternion_rebuild_its_matrix(q: np.ndarray) -> None:
    assume(not gimbal_locked(q))
    assert geodesic_deg(rpy_to_matrix(*quat_to_rpy(q)), quat_to_matrix(q)) < 1e-4


@settings(max_examples=300, deadline=None)
@given(axis=axes, angle=st.floats(-3.0, 3.0))
def test_axis_angle_rotation_vector_and_quaternion_agree(
    axis: tuple[float, float, float], angle: float
) -> None:
    a = np.array(axis) / np.linalg.norm(axis)
    q = axis_angle_to_quat(a, angle)
    r = rotvec_to_matrix(a * angle)
    assert geodesic_deg(quat_to_matrix(q), r) < 1e-4
    assert geodesic_deg(rotvec_to_matrix(matrix_to_rotvec(r)), r) < 1e-4
    assert abs(geodesic_deg(np.eye(3), r) - math.degrees(abs(angle))) < 1e-4


@settings(max_examples=200, deadline=None)
@given(a=quaternions, b=quaternions)
def test_quaternion_product_is_matrix_product(a: np.ndarray, b: np.ndarray) -> None:
    np.testing.assert_allclose(
        quat_to_matrix(quat_multiply(a, b)), quat_to_matrix(a) @ quat_to_matrix(b), atol=1e-9
    )


@settings(max_examples=100, deadline=None)
@given(axis=st.sampled_from([0, 1, 2]), angle=st.floats(-3.0, 3.0))
def test_axis_rotation_is_its_axis_angle(axis: int, angle: float) -> None:
    unit = np.eye(3)[axis]
    assert geodesic_deg(axis_rotation(axis, angle), rotvec_to_matrix(unit * angle)) < 1e-4
    if axis == 2:
        np.testing.assert_allclose(axis_rotation(2, angle)[:2, :2], planar_rotation(angle))
