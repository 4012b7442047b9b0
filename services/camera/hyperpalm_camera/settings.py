"""Camera settings: env ``HYPERPALM_CAMERA_*`` or the ``[camera]`` section of the TOML config."""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar, Literal

from pydantic import Field, PositiveFloat
from pydantic_settings import SettingsConfigDict

from hyperpalm_runtime.settings import HyperpalmSettings

DriverName = Literal["auto", "realsense", "webcam", "playback", "demo"]


class CameraSettings(HyperpalmSettings):
    """Which source feeds the hand camera topics, and how."""

    model_config = SettingsConfigDict(env_prefix="HYPERPALM_CAMERA_", extra="ignore")
    toml_section: ClassVar[str] = "camera"

    driver: DriverName = Field(
        default="auto",
        description="auto = realsense, else webcam, else (see auto_fallback_demo) the demo source",
    )
    auto_fallback_demo: bool = Field(
        default=True,
        description="auto with no camera: run the scripted demo hand (a WARNING, health "
        "degraded, frames marked synthetic) instead of failing to start; false = fail",
    )
    name: str = Field(
        default="hand", min_length=1, max_length=64, description="camera id in messages"
    )
    width: int = Field(default=640, gt=0, le=8192)
    height: int = Field(default=480, gt=0, le=8192)
    fps: float = Field(default=30.0, gt=0.0, le=240.0)
    info_period_s: float = Field(default=1.0, gt=0.0, description="CameraInfo repeat period")
    # RealSense
    serial: str = Field(default="", description="RealSense serial number; empty = first device")
    hole_filling: bool = Field(default=False, description="RealSense hole-filling filter on depth")
    reconnect_s: float = Field(default=1.0, gt=0.0, description="wait between reconnect attempts")
    timeout_ms: int = Field(default=1000, gt=0, description="frame wait before the device is lost")
    # Webcam
    webcam_index: int = Field(default=0, ge=0)
    hfov_deg: float = Field(default=65.0, gt=10.0, lt=170.0, description="webcam horizontal FOV")
    # Playback
    playback_path: Path | None = Field(default=None, description="image folder or video file")
    depth_scale_m: float = Field(default=0.001, gt=0.0, le=0.1, description="playback depth unit")
    playback_intrinsics: tuple[PositiveFloat, PositiveFloat, float, float] | None = Field(
        default=None,
        description="fx, fy, cx, cy of the played images in their own pixels (JSON list in the "
        "env); default: intrinsics.json in the folder, else from hfov_deg",
    )
    # Demo
    demo_script: Path | None = Field(default=None, description="TOML session; None = shipped one")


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

    def as_camera(self) -> CameraSettings:
        """The same device described as hand-camera settings, so the drivers can be shared."""
        return CameraSettings(
            driver=self.driver,
            name=self.name,
            width=self.width,
            height=self.height,
            fps=self.fps,
            webcam_index=self.webcam_index,
            hfov_deg=self.hfov_deg,
            serial=self.serial,
            reconnect_s=self.reconnect_s,
            timeout_ms=self.timeout_ms,
        )
