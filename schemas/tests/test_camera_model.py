"""The camera model: built from a CameraInfo, and projection undoes deprojection."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from hyperpalm_schemas import CameraInfo, Header
from hyperpalm_schemas.camera_model import Intrinsics, intrinsics_from_fov

K = Intrinsics(width=640, height=480, fx=615.0, fy=612.0, cx=320.5, cy=240.5)


def test_from_info_keeps_every_field() -> None:
    info = CameraInfo(
        header=Header(source="camera", seq=0, stamp_ns=1),
        camera="hand",
        driver="demo",
        width=640,
        height=480,
        fx=600.0,
        fy=601.0,
        cx=319.0,
        cy=241.0,
        has_depth=True,
        depth_scale_m=0.00025,
        fps=30.0,
    )
    k = Intrinsics.from_info(info)
    assert k == Intrinsics(640, 480, 600.0, 601.0, 319.0, 241.0, True, 0.00025)


def test_scaling_to_half_size_halves_the_focal_lengths() -> None:
    half = K.scaled_to(320, 240)
    assert (half.width, half.height, half.fx, half.fy) == (320, 240, 307.5, 306.0)
    assert (half.cx, half.cy) == (K.cx / 2, K.cy / 2)


def test_centre_of_the_fov_model_is_the_image_centre() -> None:
    k = intrinsics_from_fov(640, 480, 90.0)
    assert np.isclose(k.fx, 320.0) and k.fx == k.fy
    np.testing.assert_allclose(k.project(np.array([[0.0, 0.0, 1.0]])), [[319.5, 239.5]])


@settings(max_examples=200, deadline=None)
@given(
    u=st.floats(0.0, 639.0),
    v=st.floats(0.0, 479.0),
    z=st.floats(0.1, 5.0),
)
def test_project_undoes_deproject(u: float, v: float, z: float) -> None:
    p = K.deproject(np.array([u]), np.array([v]), np.array([z]))
    np.testing.assert_allclose(K.project(p), [[u, v]], atol=1e-9)
    ray = K.rays(np.array([[u, v]]))
    np.testing.assert_allclose(ray * z, p, atol=1e-12)
