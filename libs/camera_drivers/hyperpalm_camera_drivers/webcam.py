"""A USB webcam through OpenCV: colour only, intrinsics estimated from a FOV setting."""

from __future__ import annotations

import logging
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hyperpalm_camera_drivers.base import CameraDevice, Capture, DriverUnavailable
from hyperpalm_camera_drivers.fitting import fit_color
from hyperpalm_schemas.camera_model import Intrinsics, intrinsics_from_fov
from hyperpalm_schemas.control import InputSource

log = logging.getLogger("hyperpalm.camera.webcam")


def open_capture(index: int) -> Any:
    import cv2

    return cv2.VideoCapture(index)


class WebcamDriver:
    """Reads frames from ``cv2.VideoCapture(index)``; reopens it if reads keep failing."""

    name = "webcam"
    paced = False
    input_source = InputSource.LIVE

    def __init__(
        self,
        settings: CameraDevice,
        opener: Callable[[int], Any] = open_capture,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self.settings = settings
        self._opener = opener
        self._sleep = sleep
        self._cap: Any = None
        self._failures = 0

    def open(self) -> Intrinsics:
        s = self.settings
        node = Path(f"/dev/video{s.webcam_index}")
        if sys.platform.startswith("linux") and self._opener is open_capture and not node.exists():
            raise DriverUnavailable(f"{node} does not exist")
        self._start()
        if self._cap is None:
            raise DriverUnavailable(f"webcam {s.webcam_index} does not open")
        return intrinsics_from_fov(s.width, s.height, s.hfov_deg)

    def _start(self) -> None:
        import cv2

        s = self.settings
        cap = self._opener(s.webcam_index)
        if cap is None or not cap.isOpened():
            self._cap = None
            return
        cap.set(cv2.CAP_PROP_FRAME_WIDTH, s.width)
        cap.set(cv2.CAP_PROP_FRAME_HEIGHT, s.height)
        cap.set(cv2.CAP_PROP_FPS, s.fps)
        cap.set(cv2.CAP_PROP_BUFFERSIZE, 1)  # the newest frame, not a queue of stale ones
        self._cap = cap

    def grab(self) -> Capture | None:
        if self._cap is None:
            self._sleep(self.settings.reconnect_s)
            self._start()
            if self._cap is None:
                return None
        ok, image = self._cap.read()
        stamp = time.time_ns()
        if not ok or image is None:
            self._failures += 1
            if self._failures * 1000 >= self.settings.timeout_ms * self.settings.fps:
                log.warning("webcam %d stopped delivering; reopening", self.settings.webcam_index)
                self.close()
            return None
        self._failures = 0
        return Capture(fit_color(image, self.settings.width, self.settings.height), None, stamp)

    def close(self) -> None:
        if self._cap is not None:
            self._cap.release()
        self._cap = None
        self._failures = 0
