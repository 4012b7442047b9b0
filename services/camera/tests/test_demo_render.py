"""The demo renderer and driver: frame shapes, depth that matches the scripted hand, the session."""

from __future__ import annotations

import numpy as np
import pytest

from hyperpalm_camera.demo_render import DemoRenderer, load_photos
from hyperpalm_camera.demo_script import HandState
from hyperpalm_camera.drivers.demo import DemoDriver
from hyperpalm_camera.settings import CameraSettings
from hyperpalm_schemas.camera_model import intrinsics_from_fov

INTR = intrinsics_from_fov(640, 480, 69.4, has_depth=True)


@pytest.fixture(scope="module")
def renderer() -> DemoRenderer:
    return DemoRenderer(INTR, load_photos(), wall_m=1.6)


def test_shipped_photos_cover_the_scripted_gestures() -> None:
    photos = load_photos()
    assert {"three", "open", "close"} <= set(photos)
    for p in photos.values():
        assert p.image.shape[:2] == p.mask.shape and 0.05 < (p.mask > 127).mean() < 0.6


def test_frames_and_aligned_depth_have_the_camera_shape(renderer: DemoRenderer) -> None:
    color, depth, mask = renderer.render("open", HandState())
    assert color.shape == (480, 640, 3) and color.dtype == np.uint8
    assert depth.shape == (480, 640) and depth.dtype == np.uint16
    assert mask.shape == (480, 640) and mask.any()


def test_hand_depth_is_the_scripted_distance_and_the_wall_is_behind(renderer: DemoRenderer) -> None:
    _c, depth, mask = renderer.render("open", HandState(z_m=0.6))
    metres = depth * INTR.depth_scale_m
    assert np.median(metres[mask]) == pytest.approx(0.6, abs=0.01)
    assert np.median(metres[~mask]) == pytest.approx(1.6, abs=0.15)
    assert metres.min() > 0.4  # no holes, no zeros


def test_hand_moves_and_scales_with_position(renderer: DemoRenderer) -> None:
    def centre_and_area(s: HandState) -> tuple[float, int]:
        mask = renderer.render("open", s)[2]
        return float(np.nonzero(mask)[1].mean()), int(mask.sum())

    cx0, area0 = centre_and_area(HandState(x_m=0.0, z_m=0.6))
    cx1, _ = centre_and_area(HandState(x_m=0.1, z_m=0.6))
    _, area_near = centre_and_area(HandState(x_m=0.0, z_m=0.4))
    assert cx1 - cx0 == pytest.approx(INTR.fx * 0.1 / 0.6, rel=0.1)  # projected shift
    assert area_near / area0 == pytest.approx((0.6 / 0.4) ** 2, rel=0.15)


def test_yaw_tilts_the_palm_plane(renderer: DemoRenderer) -> None:
    _c, depth, mask = renderer.render("open", HandState(yaw_deg=30.0))
    ys, xs = np.nonzero(mask)
    left, right = xs < np.median(xs), xs >= np.median(xs)
    d = depth[ys, xs].astype(float)
    assert d[right].mean() < d[left].mean()  # yaw turns the right side towards the camera
    _c, flat, mask0 = renderer.render("open", HandState())
    ys0, xs0 = np.nonzero(mask0)
    assert np.ptp(flat[ys0, xs0].astype(float)) < 0.5 * np.ptp(d)


def test_a_hand_outside_the_view_leaves_the_room_only(renderer: DemoRenderer) -> None:
    _c, depth, mask = renderer.render("open", HandState(x_m=3.0, z_m=0.5))
    assert not mask.any() and depth.min() > 1000


def test_demo_driver_plays_the_scripted_session_in_order() -> None:
    d = DemoDriver(CameraSettings(driver="demo", fps=2.0))
    intr = d.open()
    assert intr.has_depth
    seen: list[str] = []
    for _ in range(int(d.script.duration_s * 2)):
        cap = d.grab()
        assert cap is not None and cap.depth is not None and cap.depth.shape == (480, 640)
        assert d.last is not None
        if not seen or seen[-1] != d.last.pose:
            seen.append(d.last.pose)
    # The shipped session: a fist, then each mode's gesture, an Open and a fist in turn.
    assert seen == [
        "close",
        "one",
        "open",
        "close",
        "two",
        "open",
        "close",
        "three",
        "open",
        "close",
    ]
