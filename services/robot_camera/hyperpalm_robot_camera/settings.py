"""Robot camera settings: env ``HYPERPALM_ROBOT_CAMERA_*`` or ``[robot_camera]`` in the TOML."""

from __future__ import annotations

from typing import ClassVar, Literal

from pydantic import Field
from pydantic_settings import SettingsConfigDict

from hyperpalm_camera_drivers.base import CameraDevice
from hyperpalm_runtime.settings import HyperpalmSettings


class RobotCameraSettings(HyperpalmSettings):
    """The robot's front camera: env ``HYPERPALM_ROBOT_CAMERA_*`` or ``[robot_camera]``."""

    model_config = SettingsConfigDict(env_prefix="HYPERPALM_ROBOT_CAMERA_", extra="ignore")
    toml_section: ClassVar[str] = "robot_camera"

    driver: Literal["webcam", "realsense"] = "webcam"
    name: str = Field(default="front", min_length=1, max_length=64)
    width: int = Field(default=640, gt=0, le=8192)
    height: int = Field(default=480, gt=0, le=8192)
    fps: float = Field(default=15.0, gt=0.0, le=120.0)
    jpeg_quality: int = Field(default=80, ge=10, le=100)
    webcam_index: int = Field(default=0, ge=0)
    hfov_deg: float = Field(default=65.0, gt=10.0, lt=170.0)
    serial: str = ""
    reconnect_s: float = Field(default=1.0, gt=0.0)
    timeout_ms: int = Field(default=1000, gt=0)

    def device(self) -> CameraDevice:
        """What the shared RealSense and webcam drivers need of these settings."""
        return CameraDevice(
            width=self.width,
            height=self.height,
            fps=self.fps,
            webcam_index=self.webcam_index,
            hfov_deg=self.hfov_deg,
            serial=self.serial,
            reconnect_s=self.reconnect_s,
            timeout_ms=self.timeout_ms,
        )
