import numpy as np

from hyperpalm_pose.geometry import R_REF, kabsch
from hyperpalm_schemas.rotations import geodesic_deg, rotvec_to_matrix


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    return rotvec_to_matrix(rng.normal(size=3))


def test_kabsch_recovers_motion() -> None:
    rng = np.random.default_rng(1)
    src = rng.normal(size=(6, 3))
    r = random_rotation(rng)
    t = np.array([0.1, -0.2, 0.5])
    r_est, t_est = kabsch(src, src @ r.T + t)
    # Exact up to floating point; the geodesic takes an arccos near 1, which turns a few ULPs of
    # the trace into ~1e-6° (one CPU's BLAS gave 1.7e-6°), so 1e-4° holds on any BLAS.
    assert geodesic_deg(r_est, r) < 1e-4 and np.allclose(t_est, t)


def test_reference_orientation_is_right_handed() -> None:
    assert np.isclose(np.linalg.det(R_REF), 1.0)
