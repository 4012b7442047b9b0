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


def pacer(in_flight: int = 1, max_wait_s: float = 0.015) -> SourcePacer[str]:
    return SourcePacer(in_flight, max_wait_s, answer_timeout_s=0.25, listen_window_s=1.0)


def test_without_answers_every_frame_goes_at_once() -> None:
    p = pacer()
    for k in range(10):
        p.hold(f"frame {k}", k / 30)
        assert p.release(k / 30) == f"frame {k}"
        p.sent(k, k / 30)
    assert p.skipped == 0


def test_a_capture_waits_for_the_answer_to_the_frame_before() -> None:
    p = pacer()
    p.answered(0, 0.0)  # a landmarker is there
    p.hold("a", 0.0)
    assert p.release(0.0) == "a"
    p.sent(1, 0.0)
    p.hold("b", 0.033)
    assert p.release(0.033) is None  # frame 1 still in MediaPipe
    p.answered(1, 0.040)
    assert p.release(0.040) == "b"  # sent the moment the landmarker is free, 7 ms old
    assert p.skipped == 0


def test_a_capture_held_too_long_is_dropped_and_a_newer_one_replaces_an_older() -> None:
    p = pacer()
    p.answered(0, 0.0)
    p.hold("a", 0.0)
    assert p.release(0.0) == "a"
    p.sent(1, 0.0)
    p.hold("b", 0.033)
    p.answered(1, 0.060)
    assert p.release(0.060) is None  # 27 ms old > 15: dropped though the landmarker is free
    assert p.skipped == 1
    p.hold("c", 0.066)
    assert p.release(0.066) == "c"
    p.sent(2, 0.066)
    p.hold("d", 0.1)
    p.hold("e", 0.105)  # d never went: replaced
    assert p.skipped == 2
    p.answered(2, 0.11)
    assert p.release(0.11) == "e"


def test_two_in_flight_allow_one_queued_and_a_later_answer_covers_earlier_frames() -> None:
    p = pacer(in_flight=2)
    p.answered(0, 0.0)
    p.sent(1, 0.0)
    p.hold("b", 0.033)
    assert p.release(0.033) == "b"
    p.sent(2, 0.033)
    p.hold("c", 0.066)
    assert p.release(0.066) is None
    p.answered(2, 0.07)  # latest-only: frame 1 was overwritten, 2's answer covers it
    assert p.in_flight(0.07) == 0


def test_a_lost_frame_blocks_only_until_its_timeout() -> None:
    p = pacer(max_wait_s=1.0)
    p.answered(0, 0.0)
    p.sent(1, 0.0)
    p.hold("b", 0.1)
    assert p.release(0.2) is None
    assert p.release(0.26) == "b"


def test_a_silent_landmarker_stops_the_pacing() -> None:
    p = SourcePacer[str](1, 10.0, answer_timeout_s=10.0, listen_window_s=1.0)
    p.answered(0, 0.0)
    p.sent(1, 0.0)
    p.hold("b", 0.5)
    assert p.release(0.5) is None
    assert p.release(1.01) == "b"  # no answer for over the listen window: nobody to pace for


def test_zero_in_flight_turns_it_off() -> None:
    p = pacer(in_flight=0)
    p.answered(0, 0.0)
    for k in range(5):
        p.hold(str(k), k / 30)
        assert p.release(k / 30) == str(k)
        p.sent(k + 1, k / 30)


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
    # A landmarker that answers every other frame interval, between two captures; unthreaded,
    # every tick also grabs a capture.
    for k in range(1, 31):
        svc.tick(k * FRAME_NS)
        if k % 2 == 0:
            answer(bus, bus.messages(keys.COLOR)[-1].header.seq)
            svc.tick(k * FRAME_NS + 20_000_000)  # the answer's own tick
    sent = bus.messages(keys.COLOR)
    assert 14 <= len(sent) <= 17  # about every other capture
    assert svc.pacer.skipped == drv.n - len(sent)
    assert f"{svc.pacer.skipped} skipped at source" in svc.health()[1]


def test_the_camera_sends_every_frame_with_no_landmarker() -> None:
    bus = MemoryBus()
    drv = EveryTick()
    svc = CameraService(bus, CameraSettings(pace_in_flight=1), drv, drv.intr, threaded=False)
    for k in range(30):
        svc.tick(k * FRAME_NS)
    assert len(bus.messages(keys.COLOR)) == 30
