"""The gesture service: colour frames -> MediaPipe landmarks -> gesture MLP -> bus."""

from __future__ import annotations

import logging
import sys
import time
from typing import ClassVar

import cv2
import numpy as np
import numpy.typing as npt

from hyperpalm_gesture.classifier import GestureClassifier, ProfileMismatchError
from hyperpalm_gesture.landmarker import HandDetection, HandLandmarker, pad_border
from hyperpalm_gesture.model_bundle import BundleMissingError
from hyperpalm_gesture.profile import Profile, profile_path
from hyperpalm_gesture.settings import GestureSettings
from hyperpalm_gesture.stability import StabilityFilter
from hyperpalm_runtime.bus import Bus
from hyperpalm_runtime.config_errors import exit_on_config_error
from hyperpalm_runtime.placement import Core
from hyperpalm_runtime.priority import raised
from hyperpalm_runtime.service import Service, run_service
from hyperpalm_runtime.settings import HyperpalmSettings
from hyperpalm_schemas import HealthStatus, keys
from hyperpalm_schemas.camera import ColorFrame
from hyperpalm_schemas.hand import Gesture, GestureLabel, HandLandmarks

log = logging.getLogger("hyperpalm.gesture")

AFTER_LANDMARKS_PRIORITY = 11
"""SCHED_FIFO for the frame's work once the landmarker is done (publishing the landmarks,
the MLP, publishing the gesture), where the loop runs SCHED_FIFO: above pose (9) and modes
(10), so the pose service, woken by these landmarks, runs on the other CPU instead of
preempting the MLP, and the gesture does not reach modes a pose estimate after the pose."""
IO_PRIORITY = AFTER_LANDMARKS_PRIORITY + 1
"""Zenoh's transmit and receive threads: above the loop at its highest, so the landmarks
leave as they are put, not after the MLP."""


class ProfileMissingError(FileNotFoundError):
    """The ``profile`` setting names a profile that was never enrolled."""


def frame_pixels(frame: ColorFrame) -> npt.NDArray[np.uint8]:
    """The BGR image of a frame, decoding JPEG if needed."""
    if frame.encoding == "bgr8":
        assert frame.image is not None
        return np.asarray(frame.image, dtype=np.uint8)
    assert frame.jpeg is not None
    image = cv2.imdecode(np.frombuffer(bytes(frame.jpeg), dtype=np.uint8), cv2.IMREAD_COLOR)
    if image is None:
        raise ValueError("undecodable JPEG frame")
    return np.asarray(image, dtype=np.uint8)


class GestureService(Service):
    """Ticks on each new colour frame (latest only, so a slow frame never queues others)."""

    name = "gesture"
    rate_hz = None
    live_settings: ClassVar[tuple[str, ...]] = ("threshold", "stability_frames")

    def __init__(
        self,
        bus: Bus,
        settings: GestureSettings,
        landmarker: HandLandmarker | None = None,
        classifier: GestureClassifier | None = None,
    ) -> None:
        super().__init__(bus)
        self.settings = settings
        self.frames = bus.latest(keys.COLOR)
        # Models load here, not at import: a missing bundle fails the start with a clear error.
        self.landmarker = landmarker or HandLandmarker.for_settings(settings)
        self.classifier = classifier or GestureClassifier(
            settings.model_path, settings.threshold, settings.threads
        )
        if settings.profile:
            path = profile_path(settings.profile)
            if not path.is_file():
                raise ProfileMissingError(
                    f"no gesture profile {settings.profile!r} at {path}: "
                    f"run hyperpalm enrol {settings.profile}"
                )
            self.classifier.use_profile(Profile.load(path))
            log.info("gesture profile %s loaded from %s", settings.profile, path)
        self.filter = StabilityFilter(settings.stability_frames)
        self.processed = 0
        self.failures = 0
        self.last_error = ""

    def apply_settings(self, new: HyperpalmSettings) -> None:
        """The classifier's threshold and the stability filter's length, from the next frame."""
        assert isinstance(new, GestureSettings)
        self.settings = new
        self.classifier.threshold = new.threshold
        self.filter.frames = new.stability_frames

    def tick(self, now_ns: int) -> None:
        frame = self.frames.take()
        if frame is None:
            return
        try:
            self.process(frame)
        except ValueError as exc:  # a bad frame must not stop the stream
            self.failures += 1
            self.last_error = str(exc)
            log.warning("frame %d skipped: %s", frame.header.seq, exc)

    def process(self, frame: ColorFrame) -> None:
        """Landmarks and gesture for one frame; publishes both."""
        start = time.perf_counter()
        origin = frame.header.origin_stamp_ns or frame.header.stamp_ns
        image = frame_pixels(frame)
        padded, dx, dy = pad_border(image, self.settings.pad_to)
        hands = self.landmarker.detect(padded, origin // 1_000_000)
        hand: HandDetection | None = hands[0] if hands else None
        if hand is not None and (dx or dy):
            pts = hand.points_px.copy()
            pts[:, 0] -= dx
            pts[:, 1] -= dy
            hand = HandDetection(pts, hand.world_m, hand.handedness, hand.score)
        landmark_ms = (time.perf_counter() - start) * 1e3
        with raised(AFTER_LANDMARKS_PRIORITY):
            self._publish(frame, origin, image.shape, hand, landmark_ms, start)

    def _publish(
        self,
        frame: ColorFrame,
        origin: int,
        shape: tuple[int, ...],
        hand: HandDetection | None,
        landmark_ms: float,
        start: float,
    ) -> None:
        """The landmarks, then the gesture from them."""
        self.bus.publish(
            keys.LANDMARKS,
            HandLandmarks(
                header=self.header(origin),
                frame_seq=frame.header.seq,
                image_width=shape[1],
                image_height=shape[0],
                detected=hand is not None,
                points_px=_tuples(hand.points_px) if hand is not None else None,
                world_m=_tuples(hand.world_m) if hand and hand.world_m is not None else None,
                handedness=hand.handedness if hand is not None else None,
                score=min(1.0, max(0.0, hand.score)) if hand is not None else 0.0,
                processing_ms=landmark_ms,
            ),
        )
        if hand is None:
            raw, confidence, probs = GestureLabel.NONE, 0.0, {}
        else:
            pred = self.classifier.predict(hand.points_px, hand.handedness)
            raw, confidence, probs = pred.label, pred.confidence, pred.probabilities
        label = self.filter.update(raw)
        self.bus.publish(
            keys.GESTURE,
            Gesture(
                header=self.header(origin),
                frame_seq=frame.header.seq,
                label=label,
                raw_label=raw,
                confidence=min(1.0, max(0.0, confidence)),
                probabilities={k: min(1.0, max(0.0, v)) for k, v in probs.items()},
                hand_present=hand is not None,
                processing_ms=(time.perf_counter() - start) * 1e3,
            ),
        )
        self.processed += 1

    def health(self) -> tuple[HealthStatus, str]:
        if self.failures and self.last_error:
            return HealthStatus.DEGRADED, f"{self.failures} bad frames; last: {self.last_error}"
        who = f", profile {self.settings.profile}" if self.classifier.profile else ""
        return HealthStatus.OK, f"{self.processed} frames, {self.frames.overwritten} skipped{who}"

    def close(self) -> None:
        self.landmarker.close()


def _tuples(a: npt.NDArray[np.float64]) -> list[tuple[float, float, float]]:
    return [(float(x), float(y), float(z)) for x, y, z in a]


def main() -> None:
    """Process entry point (``python -m hyperpalm_gesture``).

    Every thread, MediaPipe's graph included, runs SCHED_FIFO where permitted
    (``realtime_priority``, default 5: below every other loop on the path, so the gait and the
    bridge still preempt it), else at a raised ordinary priority (``nice``, default -5). On two
    cores shared with a browser and a busy process, MediaPipe then costs what it costs alone
    instead of 2-20× that (docs/benchmark.md)."""
    with exit_on_config_error("hyperpalm-gesture"):
        settings = GestureSettings()
    try:
        run_service(
            lambda bus: GestureService(bus, settings),
            realtime_priority=settings.realtime_priority,
            nice=settings.nice,
            core=Core.LANDMARKER,
            io_priority=IO_PRIORITY,
        )
    except (BundleMissingError, ProfileMissingError, ProfileMismatchError) as exc:
        sys.exit(f"hyperpalm-gesture: {exc}")
