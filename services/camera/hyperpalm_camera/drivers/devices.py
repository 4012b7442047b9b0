"""The shared device drivers (RealSense, USB webcam) registered for the hand camera."""

from __future__ import annotations

from hyperpalm_camera.drivers.base import register
from hyperpalm_camera.settings import CameraSettings
from hyperpalm_camera_drivers.realsense import RealSenseDriver
from hyperpalm_camera_drivers.webcam import WebcamDriver


@register("realsense")
def make_realsense(settings: CameraSettings) -> RealSenseDriver:
    return RealSenseDriver(settings.device(), hole_filling=settings.hole_filling)


@register("webcam")
def make_webcam(settings: CameraSettings) -> WebcamDriver:
    return WebcamDriver(settings.device())
