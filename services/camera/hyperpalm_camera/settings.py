"""Camera settings: env ``HYPERPALM_CAMERA_*`` or the ``[camera]`` section of the TOML config."""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar, Literal

from pydantic import Field, PositiveFloat
from pydantic_settings import SettingsConfigDict

from hyperpalm_camera_drivers.base import CameraDevice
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
    pace_in_flight: int = Field(
        default=0,
        ge=0,
        le=30,
        description="hold the newest capture while this many sent frames have no landmarks yet "
        "(the hand landmarker is busy): frames drop at the source, not in a queue; 1 where "
        "MediaPipe cannot keep up with the camera (docs/benchmark.md); 0 = send every frame",
    )
    pace_max_wait_ms: float = Field(
        default=40.0,
        ge=0.0,
        le=1000.0,
        description="a held capture older than this is dropped (a newer capture replaces it "
        "sooner at 30 fps): what reaches MediaPipe is at most this old",
    )
    pace_timeout_s: float = Field(
        default=0.25,
        gt=0.0,
        le=10.0,
        description="a sent frame without landmarks for this long counts as lost (never stalls)",
    )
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

    def device(self) -> CameraDevice:
        """What the shared RealSense and webcam drivers need of these settings."""
        return CameraDevice(
            width=self.width,
            height=self.height,
            fps=self.fps,
            serial=self.serial,
            webcam_index=self.webcam_index,
            hfov_deg=self.hfov_deg,
            reconnect_s=self.reconnect_s,
            timeout_ms=self.timeout_ms,
        )
