"""MediaPipe Tasks HandLandmarker on BGR frames, giving landmarks in image pixels."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import cv2
import numpy as np
import numpy.typing as npt

from hyperpalm_gesture.model_bundle import require_task

if TYPE_CHECKING:
    from hyperpalm_gesture.settings import GestureSettings

Handedness = Literal["Left", "Right"]


@dataclass(frozen=True)
class HandDetection:
    """One hand: pixel landmarks (x right, y down, z in x-pixel units), world metres, side."""

    points_px: npt.NDArray[np.float64]
    world_m: npt.NDArray[np.float64] | None
    handedness: Handedness | None
    score: float


def pad_border(bgr: npt.NDArray[np.uint8], min_side: int) -> tuple[npt.NDArray[np.uint8], int, int]:
    """Pad a small image to at least ``min_side`` square; returns (image, dx, dy) offsets.

    A hand that fills a photo edge to edge leaves the palm detector no context; a border of
    replicated edge pixels brings detection on 100x100 photos from poor to near 100 %.
    """
    h, w = bgr.shape[:2]
    dx, dy = max(0, (min_side - w) // 2), max(0, (min_side - h) // 2)
    if dx == 0 and dy == 0:
        return bgr, 0, 0
    padded = cv2.copyMakeBorder(bgr, dy, dy, dx, dx, cv2.BORDER_REPLICATE)
    return np.asarray(padded, dtype=np.uint8), dx, dy


class HandLandmarker:
    """Wraps the Tasks API; ``video=True`` tracks across frames (needs rising timestamps)."""

    def __init__(
        self,
        task_path: Path | None = None,
        video: bool = True,
        max_hands: int = 1,
        min_detection_confidence: float = 0.5,
        min_presence_confidence: float = 0.5,
        min_tracking_confidence: float = 0.5,
    ) -> None:
        # Imported here so importing this package stays cheap and model-free.
        from mediapipe.tasks.python import BaseOptions, vision

        task = require_task(task_path)
        options = vision.HandLandmarkerOptions(
            base_options=BaseOptions(model_asset_path=str(task)),
            running_mode=vision.RunningMode.VIDEO if video else vision.RunningMode.IMAGE,
            num_hands=max_hands,
            min_hand_detection_confidence=min_detection_confidence,
            min_hand_presence_confidence=min_presence_confidence,
            min_tracking_confidence=min_tracking_confidence,
        )
        self._landmarker: Any = vision.HandLandmarker.create_from_options(options)
        self.video = video
        self._last_ms = -1

    @classmethod
    def for_settings(cls, settings: GestureSettings) -> HandLandmarker:
        """The gesture service's landmarker: video mode, with its model and thresholds."""
        return cls(
            settings.task_path,
            video=True,
            max_hands=settings.max_hands,
            min_detection_confidence=settings.min_detection_confidence,
            min_presence_confidence=settings.min_presence_confidence,
            min_tracking_confidence=settings.min_tracking_confidence,
        )

    def detect(self, bgr: npt.NDArray[np.uint8], timestamp_ms: int = 0) -> list[HandDetection]:
        """Hands in one BGR frame, best first. In video mode timestamps are forced to rise."""
        import mediapipe as mp

        rgb = np.ascontiguousarray(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))
        image = mp.Image(image_format=mp.ImageFormat.SRGB, data=rgb)
        if self.video:
            ts = max(int(timestamp_ms), self._last_ms + 1)
            self._last_ms = ts
            result = self._landmarker.detect_for_video(image, ts)
        else:
            result = self._landmarker.detect(image)
        h, w = bgr.shape[:2]
        hands: list[HandDetection] = []
        for i, lms in enumerate(result.hand_landmarks or []):
            pts = np.array([[p.x * w, p.y * h, p.z * w] for p in lms], dtype=np.float64)
            world = None
            if result.hand_world_landmarks and i < len(result.hand_world_landmarks):
                world = np.array(
                    [[p.x, p.y, p.z] for p in result.hand_world_landmarks[i]], dtype=np.float64
                )
            side: Handedness | None = None
            score = 1.0
            if result.handedness and i < len(result.handedness) and result.handedness[i]:
                cat = result.handedness[i][0]
                name = cat.category_name
                side = name if name in ("Left", "Right") else None
                score = float(cat.score)
            hands.append(HandDetection(pts, world, side, score))
        hands.sort(key=lambda d: -d.score)
        return hands

    def close(self) -> None:
        self._landmarker.close()

    def __enter__(self) -> HandLandmarker:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()
