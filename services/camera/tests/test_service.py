"""The camera service on a MemoryBus: colour, depth with the colour seq, camera info, stamps."""

from __future__ import annotations

import logging
from typing import ClassVar

import numpy as np
import pytest

from hyperpalm_camera.drivers import base
from hyperpalm_camera.drivers.base import create_driver
from hyperpalm_camera.service import CameraService
from hyperpalm_camera.settings import CameraSettings
from hyperpalm_camera_drivers.base import Capture, DriverUnavailable
from hyperpalm_camera_drivers.webcam import WebcamDriver
from hyperpalm_runtime.bus import MemoryBus
from hyperpalm_schemas import HealthStatus, keys
from hyperpalm_schemas.camera_model import Intrinsics, intrinsics_from_fov
from hyperpalm_schemas.control import InputSource

SEC = 1_000_000_000


class ScriptedDriver:
    """Hands out prepared captures, then None."""

    name = "scripted"
    paced = True
    input_source = InputSource.LIVE

    def __init__(self, captures: list[Capture | None], intr: Intrinsics) -> None:
        self.captures, self.intr = captures, intr

    def open(self) -> Intrinsics:
        return self.intr

    def grab(self) -> Capture | None:
        return self.captures.pop(0) if self.captures else None

    def close(self) -> None:
        pass


def capture(stamp: int, depth: bool = True) -> Capture:
    color = np.full((480, 640, 3), stamp % 200, np.uint8)
    return Capture(color, np.full((480, 640), 700, np.uint16) if depth else None, stamp)


def test_publishes_colour_depth_and_info_with_matching_seqs_and_capture_stamps() -> None:
    bus = MemoryBus()
    intr = intrinsics_from_fov(640, 480, 69.4, has_depth=True, depth_scale_m=0.00025)
    stamps = [5 * SEC + k * 33_000_000 for k in range(3)]
    drv = ScriptedDriver([capture(s) for s in stamps], intr)
    svc = CameraService(bus, CameraSettings(), drv, intr, threaded=False)
    for k in range(4):
        svc.tick(10 * SEC + k * 33_000_000)
    colors, depths = bus.messages(keys.COLOR), bus.messages(keys.DEPTH)
    assert [c.header.stamp_ns for c in colors] == stamps
    assert all(c.header.origin_stamp_ns == c.header.stamp_ns for c in colors + depths)
    assert [d.frame_seq for d in depths] == [c.header.seq for c in colors]
    assert [d.header.stamp_ns for d in depths] == stamps
    assert all(c.encoding == "bgr8" and c.image is not None for c in colors)
    assert colors[1].image is not None
    assert int(colors[1].image[0, 0, 0]) == stamps[1] % 200  # the pixels travel intact
    assert depths[0].depth_scale_m == 0.00025 and int(depths[0].depth[3, 3]) == 700
    (info,) = bus.messages(keys.CAMERA_INFO)
    assert info.has_depth and info.driver == "scripted" and info.fx == pytest.approx(intr.fx)


def test_camera_info_repeats_every_period() -> None:
    bus = MemoryBus()
    intr = intrinsics_from_fov(640, 480, 60.0)
    svc = CameraService(
        bus, CameraSettings(info_period_s=1.0), ScriptedDriver([], intr), intr, False
    )
    for k in range(31):  # 3 s at 10 Hz
        svc.tick(k * SEC // 10)
    assert len(bus.messages(keys.CAMERA_INFO)) == 4  # at 0, 1, 2 and 3 s
    assert svc.health()[0] == HealthStatus.DEGRADED  # never got a frame


def test_colour_only_source_sends_no_depth() -> None:
    bus = MemoryBus()
    intr = intrinsics_from_fov(640, 480, 60.0)
    svc = CameraService(
        bus, CameraSettings(), ScriptedDriver([capture(1, depth=False)], intr), intr, False
    )
    svc.tick(0)
    assert len(bus.messages(keys.COLOR)) == 1 and bus.messages(keys.DEPTH) == []
    assert not bus.messages(keys.CAMERA_INFO)[0].has_depth
    assert svc.health()[0] == HealthStatus.OK


def test_demo_driver_end_to_end_on_memory_bus() -> None:
    bus = MemoryBus()
    svc = CameraService(bus, CameraSettings(driver="demo"), threaded=False)
    for k in range(5):
        svc.tick(k * SEC // 30)
    svc.close()
    colors, depths = bus.messages(keys.COLOR), bus.messages(keys.DEPTH)
    assert len(colors) == len(depths) == 5
    assert [d.frame_seq for d in depths] == [c.header.seq for c in colors]
    assert bus.messages(keys.CAMERA_INFO)[0].driver == "demo"


class Missing:
    """A camera driver whose device is not there."""

    paced = False
    input_source = InputSource.LIVE
    tried: ClassVar[list[str]] = []

    def __init__(self, name: str) -> None:
        self.name = name

    def open(self) -> Intrinsics:
        Missing.tried.append(self.name)
        raise DriverUnavailable(f"no {self.name} here")

    def grab(self) -> Capture | None:
        return None

    def close(self) -> None:
        pass


def missing(name: str) -> base.Factory:
    return lambda _s: Missing(name)


@pytest.fixture
def no_cameras(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """Neither a RealSense nor a webcam opens; returns the names ``auto`` tried, in order."""
    Missing.tried = []
    for name in ("realsense", "webcam"):
        monkeypatch.setitem(base._REGISTRY, name, missing(name))
    return Missing.tried


def test_auto_falls_back_to_the_demo_source(no_cameras: list[str]) -> None:
    driver, intr, fallback = create_driver(CameraSettings(driver="auto"))
    assert no_cameras == ["realsense", "webcam"] and driver.name == "demo" and intr.has_depth
    assert fallback == "realsense: no realsense here; webcam: no webcam here"


def test_auto_on_the_demo_source_warns_and_stays_degraded(
    no_cameras: list[str], caplog: pytest.LogCaptureFixture
) -> None:
    bus = MemoryBus()
    with caplog.at_level(logging.INFO, logger="hyperpalm.camera"):
        svc = CameraService(bus, CameraSettings(driver="auto"), threaded=False)
    (warning,) = [r for r in caplog.records if r.levelno >= logging.WARNING]
    text = warning.getMessage()
    assert warning.levelno == logging.WARNING and "SCRIPTED DEMO HAND IS DRIVING" in text
    assert "realsense: no realsense here; webcam: no webcam here" in text  # what failed
    assert "HYPERPALM_CAMERA_DRIVER=realsense" in text  # how to pick a driver
    for k in range(5):  # frames flow, and health stays degraded: it is not the camera
        svc.tick(k * SEC // 30)
    status, detail = svc.health()
    svc.close()
    assert len(bus.messages(keys.COLOR)) == 5
    assert status == HealthStatus.DEGRADED and detail.startswith("demo source:")
    assert "webcam: no webcam here" in detail
    assert bus.messages(keys.CAMERA_INFO)[0].input_source is InputSource.SYNTHETIC


def test_demo_chosen_on_purpose_is_healthy_but_synthetic(caplog: pytest.LogCaptureFixture) -> None:
    bus = MemoryBus()
    with caplog.at_level(logging.INFO, logger="hyperpalm.camera"):
        svc = CameraService(bus, CameraSettings(driver="demo"), threaded=False)
        svc.tick(0)
    status, detail = svc.health()
    svc.close()
    assert status == HealthStatus.OK and not detail.startswith("demo source:")
    assert not [r for r in caplog.records if r.levelno >= logging.WARNING]
    assert bus.messages(keys.CAMERA_INFO)[0].input_source is InputSource.SYNTHETIC


def test_auto_without_the_demo_fallback_refuses_to_start(no_cameras: list[str]) -> None:
    settings = CameraSettings(driver="auto", auto_fallback_demo=False)
    with pytest.raises(DriverUnavailable, match="webcam: no webcam here"):
        CameraService(MemoryBus(), settings, threaded=False)


def test_auto_on_a_webcam_is_healthy_and_live(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(base._REGISTRY, "realsense", missing("realsense"))
    frame = np.zeros((480, 640, 3), np.uint8)

    class Cap:
        def isOpened(self) -> bool:
            return True

        def set(self, _prop: int, _value: float) -> bool:
            return True

        def read(self) -> tuple[bool, np.ndarray]:
            return True, frame

        def release(self) -> None:
            pass

    monkeypatch.setitem(
        base._REGISTRY, "webcam", lambda s: WebcamDriver(s.device(), opener=lambda _i: Cap())
    )
    bus = MemoryBus()
    svc = CameraService(bus, CameraSettings(driver="auto"), threaded=False)
    svc.tick(0)
    status, _detail = svc.health()
    svc.close()
    assert svc.driver.name == "webcam" and status == HealthStatus.OK
    assert bus.messages(keys.CAMERA_INFO)[0].input_source is InputSource.LIVE


def test_unknown_driver_is_rejected() -> None:
    with pytest.raises(ValueError, match="unknown camera driver"):
        base.factory("kinect")
