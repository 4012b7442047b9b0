"""The grab schedule for paced sources, and polling without a thread."""

from __future__ import annotations

import numpy as np
import pytest

from hyperpalm_camera_drivers.base import Capture
from hyperpalm_camera_drivers.capture import FrameSource, next_deadline
from hyperpalm_schemas.camera_model import Intrinsics, intrinsics_from_fov
from hyperpalm_schemas.control import InputSource


def test_schedule_stays_on_the_grid_despite_late_grabs() -> None:
    period, deadline = 1 / 30, 0.0
    lateness = [0.0, 0.012, 0.030, 0.001, 0.025] * 60  # each grab starts late, never a period
    for k, late in enumerate(lateness, start=1):
        deadline = next_deadline(deadline, now=(k - 1) * period + late, period=period)
        assert deadline == pytest.approx(k * period)  # no drift after 300 frames


def test_schedule_restarts_after_a_stall_instead_of_bursting() -> None:
    period = 1 / 30
    assert next_deadline(0.0, now=1.0, period=period) == 1.0


class Counting:
    name = "counting"
    paced = True
    input_source = InputSource.SYNTHETIC

    def __init__(self) -> None:
        self.n = 0

    def open(self) -> Intrinsics:
        return intrinsics_from_fov(4, 4, 60.0)

    def grab(self) -> Capture | None:
        self.n += 1
        if self.n == 2:
            raise RuntimeError("a driver bug")
        return Capture(np.zeros((4, 4, 3), np.uint8), None, self.n)

    def close(self) -> None:
        pass


def test_unthreaded_poll_grabs_and_survives_a_failing_grab() -> None:
    src = FrameSource(Counting(), 30.0, threaded=False)
    got = [src.poll() for _ in range(3)]
    assert [c.stamp_ns if c else None for c in got] == [1, None, 3] and src.captured == 2
