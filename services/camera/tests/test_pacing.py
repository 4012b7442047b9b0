"""Frames drop at the source while the hand landmarker is busy, and the camera never stalls."""

from __future__ import annotations

import numpy as np

from hyperpalm_camera.pacing import SourcePacer
from hyperpalm_camera.service import CameraService
from hyperpalm_camera.settings import CameraSettings
from hyperpalm_camera_drivers.base import Capture
from hyperpalm_runtime.bus import MemoryBus
from hyperpalm_schemas import Header, keys
from hyperpalm_schemas.camera_model import Intrinsics, intrinsics_from_fov
from hyperpalm_schemas.control import InputSource
from hyperpalm_schemas.hand import HandLandmarks

FRAME_NS = 33_333_333


def test_without_answers_every_frame_goes() -> None:
    pacer = SourcePacer(1, 0.25, 1.0)
    for k in range(10):
        assert pacer.may_send(k / 30)
        pacer.sent(k, k / 30)
    assert pacer.skipped == 0


def test_a_frame_waits_for_the_answer_to_the_one_before() -> None:
    pacer = SourcePacer(1, 0.25, 1.0)
    pacer.answered(0, 0.0)  # a landmarker is there
    assert pacer.may_send(0.0)
    pacer.sent(1, 0.0)
    assert not pacer.may_send(0.033)  # frame 1 still in MediaPipe
    pacer.answered(1, 0.050)
    assert pacer.may_send(0.066)
    assert pacer.skipped == 1


def test_two_in_flight_allow_one_queued() -> None:
    pacer = SourcePacer(2, 0.25, 1.0)
    pacer.answered(0, 0.0)
    pacer.sent(1, 0.0)
    assert pacer.may_send(0.033)
    pacer.sent(2, 0.033)
    assert not pacer.may_send(0.066)
    pacer.answered(2, 0.07)  # a later answer covers the frames before it (latest-only)
    assert pacer.in_flight(0.07) == 0


def test_a_lost_frame_blocks_only_until_its_timeout() -> None:
    pacer = SourcePacer(1, 0.25, 1.0)
    pacer.answered(0, 0.0)
    pacer.sent(1, 0.0)
    assert not pacer.may_send(0.2)
    assert pacer.may_send(0.26)


def test_a_silent_landmarker_stops_the_pacing() -> None:
    pacer = SourcePacer(1, 10.0, 1.0)
    pacer.answered(0, 0.0)
    pacer.sent(1, 0.0)
    assert not pacer.may_send(0.5)
    assert pacer.may_send(1.01)  # no answer for over the listen window: nobody to pace for


def test_zero_in_flight_turns_it_off() -> None:
    pacer = SourcePacer(0, 0.25, 1.0)
    pacer.answered(0, 0.0)
    for k in range(5):
        assert pacer.may_send(k / 30)
        pacer.sent(k + 1, k / 30)


class EveryTick:
    """A paced driver with a fresh frame on each grab."""

    name = "scripted"
    paced = True
    input_source = InputSource.LIVE

    def __init__(self) -> None:
        self.intr = intrinsics_from_fov(640, 480, 60.0)
        self.n = 0

    def open(self) -> Intrinsics:
        return self.intr

    def grab(self) -> Capture:
        self.n += 1
        return Capture(np.zeros((480, 640, 3), np.uint8), None, self.n * FRAME_NS)

    def close(self) -> None:
        pass


def answer(bus: MemoryBus, frame_seq: int) -> None:
    bus.publish(
        keys.LANDMARKS,
        HandLandmarks(
            header=Header.make("gesture", frame_seq), frame_seq=frame_seq, image_width=640,
            image_height=480, detected=False, processing_ms=40.0,
        ),
    )  # fmt: skip


def test_the_camera_skips_captures_while_the_landmarker_is_behind() -> None:
    bus = MemoryBus()
    drv = EveryTick()
    svc = CameraService(bus, CameraSettings(pace_in_flight=1), drv, drv.intr, threaded=False)
    svc.tick(0)
    answer(bus, 0)  # a landmarker is listening
    # A landmarker that takes two frame intervals per frame: it answers every other tick.
    for k in range(1, 31):
        svc.tick(k * FRAME_NS)
        if k % 2 == 0:
            answer(bus, bus.messages(keys.COLOR)[-1].header.seq)
    sent = len(bus.messages(keys.COLOR))
    assert 14 <= sent <= 17  # about every other capture
    assert svc.pacer.skipped == 31 - sent
    assert f"{svc.pacer.skipped} skipped at source" in svc.health()[1]


def test_the_camera_sends_every_frame_with_no_landmarker() -> None:
    bus = MemoryBus()
    drv = EveryTick()
    svc = CameraService(bus, CameraSettings(), drv, drv.intr, threaded=False)
    for k in range(30):
        svc.tick(k * FRAME_NS)
    assert len(bus.messages(keys.COLOR)) == 30
