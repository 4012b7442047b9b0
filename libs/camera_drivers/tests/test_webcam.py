"""The webcam driver against a fake cv2.VideoCapture."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from hyperpalm_camera_drivers.base import CameraDevice, DriverUnavailable
from hyperpalm_camera_drivers.webcam import WebcamDriver


class FakeCapture:
    def __init__(self, frames: list[np.ndarray | None], opened: bool = True) -> None:
        self.frames = frames
        self.opened = opened
        self.props: dict[int, float] = {}
        self.released = False

    def isOpened(self) -> bool:
        return self.opened

    def set(self, prop: int, value: float) -> bool:
        self.props[prop] = value
        return True

    def read(self) -> tuple[bool, np.ndarray | None]:
        frame = self.frames.pop(0) if self.frames else None
        return frame is not None, frame

    def release(self) -> None:
        self.released = True


def make(caps: list[FakeCapture], **kw: Any) -> tuple[WebcamDriver, list[int]]:
    opened: list[int] = []

    def opener(index: int) -> FakeCapture:
        opened.append(index)
        return caps.pop(0)

    settings = CameraDevice(**kw)
    return WebcamDriver(settings, opener=opener, sleep=lambda _s: None), opened


def test_colour_only_with_fov_intrinsics_and_resize() -> None:
    frame = np.zeros((720, 1280, 3), np.uint8)
    d, opened = make([FakeCapture([frame])], webcam_index=2, hfov_deg=90.0)
    intr = d.open()
    assert opened == [2] and not intr.has_depth
    assert math.isclose(intr.fx, 320.0) and intr.fx == intr.fy
    cap = d.grab()
    assert cap is not None and cap.depth is None and cap.color.shape == (480, 640, 3)


def test_a_camera_that_does_not_open_is_unavailable() -> None:
    d, _ = make([FakeCapture([], opened=False)])
    with pytest.raises(DriverUnavailable):
        d.open()


def test_reopens_after_reads_keep_failing() -> None:
    first = FakeCapture([None] * 40)
    second = FakeCapture([np.zeros((480, 640, 3), np.uint8)])
    d, opened = make([first, second], timeout_ms=100, fps=30.0)
    d.open()
    results = [d.grab() for _ in range(3)]  # 100 ms at 30 fps = 3 failed reads
    assert results == [None, None, None] and first.released
    assert d.grab() is not None and len(opened) == 2  # reopened on the next grab
