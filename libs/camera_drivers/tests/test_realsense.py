"""The RealSense driver against a fake pyrealsense2, plus one test for a real D435."""

from __future__ import annotations

import os
import sys
import time
from typing import Any

import numpy as np
import pytest

from hyperpalm_camera_drivers import fake_realsense as fake_rs
from hyperpalm_camera_drivers.base import CameraDevice, DriverUnavailable
from hyperpalm_camera_drivers.realsense import RealSenseDriver, import_sdk


@pytest.fixture(autouse=True)
def _reset() -> None:
    fake_rs.SDK.reset()


class Clock:
    def __init__(self) -> None:
        self.t = 100.0
        self.slept: list[float] = []

    def sleep(self, s: float) -> None:
        self.slept.append(s)
        self.t += s

    def __call__(self) -> float:
        return self.t


def driver(clock: Clock | None = None, hole_filling: bool = False, **kw: Any) -> RealSenseDriver:
    clock = clock or Clock()
    return RealSenseDriver(
        CameraDevice(**kw),
        rs=fake_rs,
        hole_filling=hole_filling,
        sleep=clock.sleep,
        monotonic=clock,
    )


def test_open_configures_aligned_streams_and_reports_intrinsics() -> None:
    fake_rs.SDK.devices = ["111", "222"]
    fake_rs.SDK.depth_scale = 0.00025
    intr = driver().open()
    started = fake_rs.SDK.started[-1]
    assert started["device"] == "111"
    assert ("color", 640, 480, "bgr8", 30) in started["streams"]
    assert ("depth", 640, 480, "z16", 30) in started["streams"]
    assert (intr.fx, intr.fy, intr.cx, intr.cy) == (615.0, 616.0, 321.5, 239.0)
    assert intr.has_depth and intr.depth_scale_m == 0.00025


def test_picks_device_by_serial_and_refuses_a_missing_one() -> None:
    fake_rs.SDK.devices = ["111", "222"]
    driver(serial="222").open()
    assert fake_rs.SDK.started[-1]["device"] == "222"
    with pytest.raises(DriverUnavailable, match="333"):
        driver(serial="333").open()


def test_no_device_or_no_sdk_is_unavailable(monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(DriverUnavailable):
        driver().open()
    monkeypatch.setitem(sys.modules, "pyrealsense2", None)  # import raises ImportError
    with pytest.raises(DriverUnavailable):
        import_sdk()


def test_grab_returns_depth_aligned_to_colour_with_host_stamp() -> None:
    fake_rs.SDK.devices = ["111"]
    fake_rs.SDK.frames = [fake_rs.frameset()]
    d = driver()
    d.open()
    before = time.time_ns()
    cap = d.grab()
    assert cap is not None and cap.depth is not None
    assert cap.color.shape == (480, 640, 3) and cap.depth.dtype == np.uint16
    assert cap.depth[100, 100] == 501  # went through rs.align
    assert cap.depth[0, 0] == 1  # no hole filling unless asked
    assert before <= cap.stamp_ns <= time.time_ns()  # hardware clock: stamped on arrival


def test_hole_filling_and_global_time_stamps() -> None:
    fake_rs.SDK.devices = ["111"]
    fake_rs.SDK.frames = [fake_rs.frameset(1.7e12, "global_time")]
    d = driver(hole_filling=True)
    d.open()
    cap = d.grab()
    assert cap is not None and cap.depth is not None
    assert cap.depth[0, 0] == 7
    assert cap.stamp_ns == int(1.7e12 * 1e6)


def test_colour_only_mode_enables_no_depth() -> None:
    fake_rs.SDK.devices = ["111"]
    fake_rs.SDK.frames = [fake_rs.frameset()]
    d = RealSenseDriver(CameraDevice(), rs=fake_rs, with_depth=False)
    assert not d.open().has_depth
    assert [s[0] for s in fake_rs.SDK.started[-1]["streams"]] == ["color"]
    cap = d.grab()
    assert cap is not None and cap.depth is None


def test_reconnects_after_unplug_to_the_same_device() -> None:
    fake_rs.SDK.devices = ["111", "222"]
    fake_rs.SDK.frames = [fake_rs.frameset(), RuntimeError("device disconnected")]
    clock = Clock()
    d = driver(clock, serial="222", reconnect_s=0.5)
    d.open()
    assert d.grab() is not None
    assert d.grab() is None and not d.connected  # unplugged
    fake_rs.SDK.devices = ["111"]
    assert d.grab() is None and not d.connected  # still gone: waits, does not start "111"
    fake_rs.SDK.devices = ["111", "222"]
    fake_rs.SDK.frames = [fake_rs.frameset()]
    cap = d.grab()
    assert cap is not None and d.connected and d.reconnects == 1
    assert fake_rs.SDK.started[-1]["device"] == "222"
    assert clock.slept and all(s <= 0.5 for s in clock.slept)  # retried at reconnect_s


@pytest.mark.hardware
@pytest.mark.skipif(os.environ.get("HYPERPALM_HARDWARE") != "1", reason="needs a RealSense")
def test_real_d435_streams_aligned_depth() -> None:
    d = RealSenseDriver(CameraDevice())
    intr = d.open()
    try:
        caps = [d.grab() for _ in range(30)]
    finally:
        d.close()
    got = [c for c in caps if c is not None]
    assert got and intr.has_depth and 0 < intr.depth_scale_m < 0.01
    assert all(c.depth is not None and c.depth.shape == c.color.shape[:2] for c in got)


def test_a_device_plugged_in_after_start_is_picked_up() -> None:
    d = driver(Clock())
    assert d.grab() is None  # nothing attached, never opened
    fake_rs.SDK.devices = ["555"]
    fake_rs.SDK.frames = [fake_rs.frameset()]
    assert d.grab() is not None and fake_rs.SDK.started[-1]["device"] == "555"
