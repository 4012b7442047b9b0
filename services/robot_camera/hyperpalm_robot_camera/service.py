"""The robot's front camera: JPEG frames on ``keys.ROBOT_CAMERA`` from a USB or RealSense camera.

Runs on the robot as its own process: ``python -m hyperpalm_robot_camera``. (The sim
renderer's frames are published by the servo bridge's sim driver instead.) It sends no
CameraInfo: that key is the hand camera's, whose ``input_source`` says whether commands come
from a real hand, and this camera's frames feed no command.
"""

from __future__ import annotations

import logging
from typing import ClassVar

import numpy as np

from hyperpalm_camera_drivers.base import CameraDriver, DriverUnavailable
from hyperpalm_camera_drivers.capture import FrameSource
from hyperpalm_robot.jpeg import encode_jpeg
from hyperpalm_robot_camera.settings import RobotCameraSettings
from hyperpalm_runtime.bus import Bus
from hyperpalm_runtime.service import Service, run_service
from hyperpalm_schemas import HealthStatus, keys
from hyperpalm_schemas.camera import ColorFrame

log = logging.getLogger("hyperpalm.robot_camera")


def make_driver(settings: RobotCameraSettings) -> CameraDriver:
    """The configured device; its module is imported only when chosen, as the webcam's needs
    OpenCV (the ``webcam`` extra) and the RealSense's needs pyrealsense2 (``realsense``)."""
    if settings.driver == "realsense":
        from hyperpalm_camera_drivers.realsense import RealSenseDriver

        return RealSenseDriver(settings.device(), with_depth=False)
    from hyperpalm_camera_drivers.webcam import WebcamDriver

    return WebcamDriver(settings.device())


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
        jpeg = encode_jpeg(capture.color, self.settings.jpeg_quality)
        header = self.header(capture.stamp_ns).model_copy(update={"stamp_ns": capture.stamp_ns})
        self.bus.publish(
            keys.ROBOT_CAMERA,
            ColorFrame(
                header=header, camera=self.settings.name, encoding="jpeg", width=w, height=h,
                jpeg=np.frombuffer(jpeg, np.uint8),
            ),
        )  # fmt: skip

    def health(self) -> tuple[HealthStatus, str]:
        if self.source.captured == 0:
            return HealthStatus.DEGRADED, f"{self.driver.name}: no frame yet"
        return HealthStatus.OK, f"{self.driver.name}: {self.source.captured} frames"

    def close(self) -> None:
        self.source.close()


def main() -> None:
    run_service(lambda bus: RobotCameraService(bus, RobotCameraSettings()))


if __name__ == "__main__":
    main()
