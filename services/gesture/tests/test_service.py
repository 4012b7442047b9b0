"""The service on a MemoryBus, fed real photos as colour frames, publishes the right gestures."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

from hyperpalm_gesture.service import GestureService
from hyperpalm_gesture.settings import GestureSettings
from hyperpalm_runtime.bus import MemoryBus
from hyperpalm_schemas import Header, keys
from hyperpalm_schemas.camera import ColorFrame
from hyperpalm_schemas.hand import GestureLabel as G

# HaGRID crops shipped with the camera's demo source (CC BY-SA 4.0 variant, see ATTRIBUTION.md)
ASSETS = Path(__file__).resolve().parents[2] / "camera" / "hyperpalm_camera" / "assets"
PHOTOS = {"close": G.CLOSE, "one": G.ONE, "two": G.TWO, "three": G.THREE, "open": G.OPEN}
PERSON = Path(__file__).resolve().parent / "data" / "person"


@pytest.fixture(scope="module")
def service(task_path: Path) -> Iterator[GestureService]:
    svc = GestureService(MemoryBus(), GestureSettings(task_path=task_path, stability_frames=3))
    yield svc
    svc.close()


def frame(image: np.ndarray, seq: int, jpeg: bool = False) -> ColorFrame:
    h, w = image.shape[:2]
    header = Header(source="camera", seq=seq, stamp_ns=seq * 33_000_000 + 7, origin_stamp_ns=0)
    if jpeg:
        data = np.frombuffer(cv2.imencode(".jpg", image)[1].tobytes(), dtype=np.uint8)
        return ColorFrame(
            header=header, camera="test", encoding="jpeg", width=w, height=h, jpeg=data
        )
    return ColorFrame(header=header, camera="test", encoding="bgr8", width=w, height=h, image=image)


def photo(name: str) -> np.ndarray:
    image = cv2.imread(str(ASSETS / f"{name}.jpg"))
    assert image is not None
    return np.asarray(image, dtype=np.uint8)


def test_publishes_gestures_of_real_photos(service: GestureService) -> None:
    bus = service.bus
    assert isinstance(bus, MemoryBus)
    seq = 0
    for name, expected in PHOTOS.items():
        image = photo(name)
        for _ in range(4):  # the stability filter needs 3 equal frames
            seq += 1
            bus.publish(keys.COLOR, frame(image, seq, jpeg=seq % 2 == 0))
            service.tick(0)
        gestures = bus.messages(keys.GESTURE)
        last = gestures[-1]
        assert last.raw_label == expected and last.label == expected, name
        assert last.hand_present and last.confidence >= 0.80
        assert last.header.origin_stamp_ns == seq * 33_000_000 + 7
        assert last.frame_seq == seq and last.processing_ms > 0
    landmarks = bus.messages(keys.LANDMARKS)
    assert len(landmarks) == seq == len(bus.messages(keys.GESTURE))
    lm = landmarks[-1]
    assert lm.detected and lm.points_px is not None and lm.handedness in ("Left", "Right")
    xs = [p[0] for p in lm.points_px]
    assert 0 <= min(xs) < max(xs) <= lm.image_width


def test_no_hand_and_latest_only(service: GestureService) -> None:
    bus = service.bus
    assert isinstance(bus, MemoryBus)
    before = len(bus.messages(keys.GESTURE))
    blank = np.full((240, 320, 3), 127, dtype=np.uint8)
    for seq in range(100, 103):  # three frames arrive before one tick: only the newest counts
        bus.publish(keys.COLOR, frame(blank, seq))
    service.tick(0)
    service.tick(0)  # nothing new: nothing published
    gestures = bus.messages(keys.GESTURE)[before:]
    assert len(gestures) == 1 and gestures[0].frame_seq == 102
    assert not gestures[0].hand_present and gestures[0].raw_label == G.NONE
    assert not bus.messages(keys.LANDMARKS)[-1].detected


def test_small_photo_padding(task_path: Path) -> None:
    """A 100x100 sign-language photo needs the pad_to border to find the hand."""
    image = np.asarray(cv2.imread(str(next((PERSON / "Open").glob("*.JPG")))), dtype=np.uint8)
    svc = GestureService(MemoryBus(), GestureSettings(task_path=task_path, pad_to=200))
    try:
        for seq in range(1, 4):
            svc.bus.publish(keys.COLOR, frame(image, seq))
            svc.tick(0)
        lm = svc.bus.messages(keys.LANDMARKS)[-1]
        assert lm.detected and lm.points_px is not None
        assert all(-20 < x < 120 and -20 < y < 120 for x, y, _ in lm.points_px)
        assert svc.bus.messages(keys.GESTURE)[-1].label == G.OPEN
    finally:
        svc.close()


def test_missing_bundle_fails_at_start(tmp_path: Path) -> None:
    from hyperpalm_gesture.model_bundle import BundleMissingError

    with pytest.raises(BundleMissingError):
        GestureService(MemoryBus(), GestureSettings(task_path=tmp_path / "none.task"))


def test_the_work_after_the_landmarker_runs_above_pose_and_modes(service: GestureService) -> None:
    """With the loop at SCHED_FIFO 5, MediaPipe runs at 5 and what follows it (publishing the
    landmarks, the MLP, publishing the gesture) above the pose and modes services, so the pose
    service woken by the landmarks cannot preempt the MLP on the landmarker's CPU; then back
    at 5 for the next frame."""
    from hyperpalm_gesture.service import AFTER_LANDMARKS_PRIORITY

    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(5))
    except (AttributeError, OSError):
        pytest.skip("SCHED_FIFO not permitted here (needs root, CAP_SYS_NICE or an rtprio limit)")
    seen: list[tuple[str, int]] = []
    bus = service.bus
    assert isinstance(bus, MemoryBus)
    detect, predict, publish = service.landmarker.detect, service.classifier.predict, bus.publish

    def now() -> int:
        return os.sched_getparam(0).sched_priority

    def spy_detect(*a: Any) -> Any:
        seen.append(("detect", now()))
        return detect(*a)

    def spy_predict(*a: Any) -> Any:
        seen.append(("predict", now()))
        return predict(*a)

    def spy_publish(topic: Any, message: Any, **params: str) -> None:
        seen.append((topic.name, now()))
        publish(topic, message, **params)

    service.landmarker.detect = spy_detect
    service.classifier.predict = spy_predict
    bus.publish = spy_publish
    try:
        publish(keys.COLOR, frame(photo("open"), 500))
        service.tick(0)
        after = now()
    finally:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
        del service.landmarker.detect, service.classifier.predict, bus.publish
    high = AFTER_LANDMARKS_PRIORITY
    assert seen == [
        ("detect", 5),
        (keys.LANDMARKS.name, high),
        ("predict", high),
        (keys.GESTURE.name, high),
    ]
    assert after == 5
