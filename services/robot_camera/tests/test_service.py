"""The robot camera: JPEG frames of the newest capture, thinned to the configured rate."""

from __future__ import annotations

import io

import numpy as np
from PIL import Image

from hyperpalm_camera_drivers.base import Capture, DriverUnavailable
from hyperpalm_robot_camera.service import RobotCameraService
from hyperpalm_robot_camera.settings import RobotCameraSettings
from hyperpalm_runtime.bus import MemoryBus
from hyperpalm_schemas import keys
from hyperpalm_schemas.camera_model import Intrinsics, intrinsics_from_fov
from hyperpalm_schemas.control import InputSource


class Camera:
    name = "fake"
    paced = False
    input_source = InputSource.LIVE

    def __init__(self, stamps: list[int]) -> None:
        self.stamps = stamps

    def open(self) -> Intrinsics:
        return intrinsics_from_fov(320, 240, 60.0)

    def grab(self) -> Capture | None:
        if not self.stamps:
            return None
        image = np.zeros((240, 320, 3), np.uint8)
        image[80:160, 120:200, 2] = 255  # a red square (BGR)
        return Capture(image, None, self.stamps.pop(0))

    def close(self) -> None:
        pass


def test_publishes_decodable_jpeg_at_the_configured_rate() -> None:
    bus = MemoryBus()
    stamps = [k * 33_333_333 for k in range(1, 7)]  # a 30 fps camera
    svc = RobotCameraService(
        bus, RobotCameraSettings(fps=15.0), Camera(list(stamps)), threaded=False
    )
    for k in range(7):
        svc.tick(k)
    frames = bus.messages(keys.ROBOT_CAMERA)
    assert [f.header.stamp_ns for f in frames] == stamps[::2]  # every other frame
    f = frames[0]
    assert f.encoding == "jpeg" and f.jpeg is not None and (f.width, f.height) == (320, 240)
    rgb = np.asarray(Image.open(io.BytesIO(f.jpeg.tobytes())).convert("RGB"))
    assert rgb.shape == (240, 320, 3)
    assert rgb[120, 160, 0] > 200 and rgb[120, 160, 2] < 30 and rgb[5, 5, 0] < 30
    # keys.CAMERA_INFO is the hand camera's: downstream reads its input_source as the
    # provenance of every command, and the robot's (live) camera must not vouch for the hand.
    assert bus.messages(keys.CAMERA_INFO) == []


def test_keeps_running_without_a_camera_and_picks_it_up_later() -> None:
    class Late(Camera):
        def __init__(self) -> None:
            super().__init__([])
            self.attached = False

        def open(self) -> Intrinsics:
            raise DriverUnavailable("not yet")

        def grab(self) -> Capture | None:
            return super().grab() if self.attached else None

    bus = MemoryBus()
    cam = Late()
    svc = RobotCameraService(bus, RobotCameraSettings(), cam, threaded=False)
    svc.tick(0)
    assert bus.messages(keys.ROBOT_CAMERA) == []
    cam.attached, cam.stamps = True, [10]
    svc.tick(1)
    assert len(bus.messages(keys.ROBOT_CAMERA)) == 1
