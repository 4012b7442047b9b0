"""Every driver says whether its frames are live, and CameraInfo carries it downstream."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from hyperpalm_camera.drivers import base
from hyperpalm_camera.drivers.playback import PlaybackDriver
from hyperpalm_camera.service import CameraService
from hyperpalm_camera.settings import CameraSettings
from hyperpalm_camera_drivers import fake_realsense as fake_rs
from hyperpalm_camera_drivers.base import CameraDriver
from hyperpalm_camera_drivers.realsense import RealSenseDriver
from hyperpalm_camera_drivers.webcam import WebcamDriver
from hyperpalm_runtime.bus import MemoryBus
from hyperpalm_schemas import keys
from hyperpalm_schemas.control import InputSource

LIVE, SYNTHETIC = InputSource.LIVE, InputSource.SYNTHETIC
EXPECTED = {"realsense": LIVE, "webcam": LIVE, "playback": SYNTHETIC, "demo": SYNTHETIC}


class OpenCapture:
    """cv2.VideoCapture that is open and hands out black frames."""

    def isOpened(self) -> bool:
        return True

    def set(self, _prop: int, _value: float) -> bool:
        return True

    def read(self) -> tuple[bool, np.ndarray]:
        return True, np.zeros((480, 640, 3), np.uint8)

    def release(self) -> None:
        pass


def test_every_registered_driver_declares_live_or_synthetic() -> None:
    # A new driver must be classified here: UNKNOWN would make real servos refuse it anyway,
    # but the choice should be made on purpose.
    assert set(base._FACTORIES) == set(EXPECTED)
    for name, expected in EXPECTED.items():
        driver = base.factory(name)(CameraSettings())
        assert driver.input_source is expected, name


def info_of(driver: CameraDriver, settings: CameraSettings) -> InputSource:
    bus = MemoryBus()
    svc = CameraService(bus, settings, driver, threaded=False)
    svc.tick(0)
    svc.close()
    (info,) = bus.messages(keys.CAMERA_INFO)
    assert info.driver == driver.name
    return info.input_source


def test_camera_info_says_live_for_a_realsense() -> None:
    fake_rs.SDK.reset()
    fake_rs.SDK.devices = ["111"]
    s = CameraSettings(driver="realsense")
    assert info_of(RealSenseDriver(s.device(), rs=fake_rs), s) is LIVE


def test_camera_info_says_live_for_a_webcam() -> None:
    s = CameraSettings(driver="webcam")
    drv = WebcamDriver(s.device(), opener=lambda _i: OpenCapture(), sleep=lambda _s: None)
    assert info_of(drv, s) is LIVE


def test_camera_info_says_synthetic_for_playback(tmp_path: Path) -> None:
    cv2.imwrite(str(tmp_path / "000.png"), np.zeros((48, 64, 3), np.uint8))
    s = CameraSettings(driver="playback", playback_path=tmp_path)
    assert info_of(PlaybackDriver(s), s) is SYNTHETIC


def test_camera_info_says_synthetic_for_the_demo_source() -> None:
    bus = MemoryBus()
    svc = CameraService(bus, CameraSettings(driver="demo"), threaded=False)
    svc.tick(0)
    svc.close()
    (info,) = bus.messages(keys.CAMERA_INFO)
    assert info.driver == "demo" and info.input_source is SYNTHETIC
