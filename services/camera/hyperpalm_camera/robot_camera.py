"""The robot's front camera: JPEG frames on ``keys.ROBOT_CAMERA`` from a USB or RealSense camera.

Runs on the robot as its own process: ``python -m hyperpalm_camera.robot_camera``. (The sim
renderer's frames are published by the servo bridge's sim driver instead.) It sends no
CameraInfo: that key is the hand camera's, whose ``input_source`` says whether commands come
from a real hand, and this camera's frames feed no command.
"""

from __future__ import annotations

import logging
from typing import ClassVar

import cv2
import numpy as np

from hyperpalm_camera.capture import FrameSource
from hyperpalm_camera.drivers.base import CameraDriver, DriverUnavailable
from hyperpalm_camera.drivers.realsense import RealSenseDriver
from hyperpalm_camera.drivers.webcam import WebcamDriver
from hyperpalm_camera.settings import RobotCameraSettings
from hyperpalm_runtime.bus import Bus
from hyperpalm_runtime.service import Service, run_service
from hyperpalm_runtime.settings import RuntimeSettings
from hyperpalm_schemas import HealthStatus, keys
from hyperpalm_schemas.camera import ColorFrame

log = logging.getLogger("hyperpalm.robot_camera")


def encode_jpeg(image: np.ndarray, quality: int) -> np.ndarray:
    """JPEG bytes of a BGR image, as a uint8 array."""
    ok, buf = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise ValueError("JPEG encoding failed")
    return np.asarray(buf, dtype=np.uint8).reshape(-1)


def make_driver(settings: RobotCameraSettings) -> CameraDriver:
    cam = settings.as_camera()
    if settings.driver == "realsense":
        return RealSenseDriver(cam, with_depth=False)
    return WebcamDriver(cam)


class RobotCameraService(Service):
    """Encodes the newest frame as JPEG and publishes it; colour only."""

    name: ClassVar[str] = "robot_camera"
    rate_hz: ClassVar[float | None] = None
    idle_period_s: ClassVar[float] = 0.1

    def __init__(
        self,
        bus: Bus,
        settings: RobotCameraSettings,
        driver: CameraDriver | None = None,
        threaded: bool = True,
    ) -> None:
        super().__init__(bus)
        self.settings = settings
        self.driver = driver or make_driver(settings)
        try:
            self.driver.open()
        except DriverUnavailable as exc:  # keep running: the grab thread retries the device
            log.warning("robot camera %s not available yet: %s", self.driver.name, exc)
        self.source = FrameSource(self.driver, settings.fps, threaded, on_frame=bus.wake.set)
        self._min_gap_ns = int(0.9e9 / settings.fps)  # a faster camera is thinned to fps
        self._last_ns: int | None = None

    def tick(self, now_ns: int) -> None:
        capture = self.source.poll()
        if capture is None or (
            self._last_ns is not None and capture.stamp_ns - self._last_ns < self._min_gap_ns
        ):
            return
        self._last_ns = capture.stamp_ns
        h, w = capture.color.shape[:2]
        header = self.header(capture.stamp_ns).model_copy(update={"stamp_ns": capture.stamp_ns})
        self.bus.publish(
            keys.ROBOT_CAMERA,
            ColorFrame(
                header=header, camera=self.settings.name, encoding="jpeg", width=w, height=h,
                jpeg=encode_jpeg(capture.color, self.settings.jpeg_quality),
            ),
        )  # fmt: skip

    def health(self) -> tuple[HealthStatus, str]:
        if self.source.captured == 0:
            return HealthStatus.DEGRADED, f"{self.driver.name}: no frame yet"
        return HealthStatus.OK, f"{self.driver.name}: {self.source.captured} frames"

    def close(self) -> None:
        self.source.close()


def main() -> None:
    run_service(lambda bus: RobotCameraService(bus, RobotCameraSettings()), RuntimeSettings())


if __name__ == "__main__":
    main()
