"""Servo bridge settings: env HYPERPALM_SERVO_BRIDGE_*, or the [servo_bridge] TOML section."""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import Field, field_validator
from pydantic_settings import SettingsConfigDict

from hyperpalm_runtime.settings import HyperpalmSettings
from hyperpalm_servo_bridge.drivers.base import names as driver_names


class ServoBridgeSettings(HyperpalmSettings):
    """Which driver, where the hardware is, and every safety time and speed."""

    model_config = SettingsConfigDict(env_prefix="HYPERPALM_SERVO_BRIDGE_", extra="ignore")
    toml_section = "servo_bridge"

    driver: str = Field(
        default="dry-run",
        description="dry-run (default: moves nothing), sim, pca9685, feetech or dynamixel",
    )
    calibration_file: Path | None = Field(
        default=None, description="TOML/JSON calibration; hardware drivers refuse to run without"
    )
    port: str = "/dev/ttyUSB0"
    baudrate: int = Field(default=1_000_000, gt=0)
    bus_timeout_ms: float = Field(default=20.0, gt=0.0, le=1000.0)
    feetech_series: Literal["sts", "scs"] = "sts"
    i2c_bus: int = Field(default=1, ge=0)
    i2c_address: int = Field(default=0x40, ge=0x03, le=0x77)
    pwm_hz: float = Field(default=50.0, ge=24.0, le=1526.0)
    imu: Literal["none", "bno055"] = Field(
        default="none",
        description="body orientation for robot/body_state when the driver has none (hardware)",
    )
    imu_i2c_bus: int = Field(default=1, ge=0)
    imu_address: int = Field(default=0x28, ge=0x03, le=0x77)
    imu_placement: Literal["P0", "P1", "P2", "P3", "P4", "P5", "P6", "P7"] = Field(
        default="P1", description="BNO055 mounting placement (datasheet section 3.4)"
    )

    watchdog_hold_ms: float = Field(default=100.0, gt=0.0)
    watchdog_sit_ms: float = Field(default=1000.0, gt=0.0)
    watchdog_hold_pose: Literal["last", "stand"] = Field(
        default="stand",
        description="while holding, put every foot down by settling to the stance (a trot frozen "
        "on two legs tips over otherwise), or hold the last command",
    )
    watchdog_hold_settle_rps: float = Field(
        default=3.0,
        gt=0.0,
        le=7.0,
        description="joint speed of that settling: the swing feet must land before the body tips",
    )
    sit_speed_rps: float = Field(default=0.5, gt=0.0, le=3.0)
    sit_settle_ms: float = Field(default=300.0, ge=0.0)
    sit_hip_height_m: float = Field(default=0.08, gt=0.0)
    max_speed_rps: float = Field(
        default=7.0, gt=0.0, description="per-joint rate limit; capped at the servo's no-load speed"
    )
    startup_ramp_s: float = Field(default=2.0, gt=0.0)
    lease_ms: float = Field(default=500.0, gt=0.0)
    max_target_age_ms: float = Field(
        default=500.0, ge=0.0, description="refuse targets stamped further from now; 0 = off"
    )
    safety_period_s: float = Field(default=0.5, gt=0.0, description="SafetyState heartbeat")
    camera_hz: float = Field(default=10.0, ge=0.0, description="robot camera rate; 0 = off")
    allow_synthetic_input: bool = Field(
        default=False,
        description="let a real servo driver move on commands derived from a demo or playback "
        "camera (bench tests on purpose); the sim and dry-run drivers always may",
    )
    max_bus_faults: int = Field(
        default=10,
        ge=1,
        description="consecutive ticks with a driver failure that latch the e-stop",
    )

    @field_validator("driver")
    @classmethod
    def _known_driver(cls, v: str) -> str:
        # A misspelt driver fails when the settings load (and in the compose test), not later
        # inside the service's start-up.
        if v not in driver_names():
            raise ValueError(f"unknown servo driver {v!r}; known: {', '.join(driver_names())}")
        return v
