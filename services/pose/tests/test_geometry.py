import numpy as np

from hyperpalm_pose.geometry import (
    R_REF,
    euler_zyx_deg,
    geodesic_deg,
    kabsch,
    matrix_to_quat,
    quat_to_matrix,
    rot_xyz,
    rotvec_to_matrix,
)


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    return rotvec_to_matrix(rng.normal(size=3))


def test_quaternion_round_trip() -> None:
    rng = np.random.default_rng(0)
    for _ in range(50):
        r = random_rotation(rng)
        q = matrix_to_quat(r)
        assert abs(np.linalg.norm(q) - 1) < 1e-9 and q[0] >= 0
        assert geodesic_deg(quat_to_matrix(q), r) < 1e-4


def test_euler_matches_composition() -> None:
    r = rot_xyz(2, np.radians(20)) @ rot_xyz(1, np.radians(-10)) @ rot_xyz(0, np.radians(5))
    assert np.allclose(euler_zyx_deg(r), [5, -10, 20])


def test_kabsch_recovers_motion() -> None:
    rng = np.random.default_rng(1)
    src = rng.normal(size=(6, 3))
    r = random_rotation(rng)
    t = np.array([0.1, -0.2, 0.5])
    r_est, t_est = kabsch(src, src @ r.T + t)
    # 1e-5°: exact up to floating point on any BLAS (one CPU's gave 1.7e-6°).
    assert geodesic_deg(r_est, r) < 1e-5 and np.allclose(t_est, t)


def test_reference_orientation_is_right_handed() -> None:
    assert np.isclose(np.linalg.det(R_REF), 1.0)
