"""Settings of the gait service (env ``HYPERPALM_GAIT_*`` or the ``[gait]`` TOML section)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field
from pydantic_settings import SettingsConfigDict

from hyperpalm_robot.gait_controller import WALK_REACH_M
from hyperpalm_runtime.settings import HyperpalmSettings


class GaitSettings(HyperpalmSettings):
    """Trot timing, velocity envelope, smoothing, and what to do when commands expire."""

    model_config = SettingsConfigDict(env_prefix="HYPERPALM_GAIT_", extra="ignore")
    toml_section = "gait"

    commander: str = Field(
        default="", max_length=64, description="lease id in JointTargets; empty: gait-<host>-<pid>"
    )
    period_s: float = Field(default=0.36, gt=0.1, le=2.0, description="full trot cycle")
    duty: float = Field(default=0.5, ge=0.5, lt=0.9, description="stance fraction")
    step_height_m: float = Field(default=0.035, gt=0.0, le=0.08)
    max_vx_mps: float = Field(default=0.3, ge=0.0, le=0.5)
    max_vy_mps: float = Field(default=0.2, ge=0.0, le=0.5)
    max_yaw_rate_rps: float = Field(default=1.0, ge=0.0, le=2.0)
    walk_reach_m: float = Field(
        default=WALK_REACH_M,
        gt=0.15,
        le=0.238,
        description="while walking, lower the body past this leg span",
    )
    walk_tilt_rad: float = Field(
        default=0.15, ge=0.0, le=0.35, description="roll and pitch cap while walking"
    )
    joint_speed_fraction: float = Field(
        default=0.8,
        gt=0.0,
        le=1.0,
        description="joint speed cap, fraction of the servo no-load speed",
    )
    accel_mps2: float = Field(default=0.6, gt=0.0, description="walking speed slew")
    yaw_accel_rps2: float = Field(default=3.0, gt=0.0)
    pose_rate_mps: float = Field(default=0.15, gt=0.0, description="body shift slew")
    pose_rate_rps: float = Field(default=1.0, gt=0.0, description="body tilt slew")
    balance: bool = Field(
        default=True,
        description="close the loop on the measured body state (robot/body_state) while it "
        "is fresh: level the body through the legs and step under it; open loop without one",
    )
    body_state_max_age_ms: float = Field(
        default=50.0,
        gt=0.0,
        le=500.0,
        description="older body states are not used (the bridge and gait share the robot's clock)",
    )
    max_command_age_ms: float = Field(
        default=1000.0,
        ge=0.0,
        description="ignore body commands stamped longer ago than this (0: off); needs the "
        "operator PC and robot clocks synced within it (NTP)",
    )
    stall_ms: float = Field(
        default=1000.0,
        gt=0.0,
        description="a tick this late means the loop was frozen: disarm and stand up again from "
        "the measured joints. As long as the bridge's watchdog waits before it sits, so a "
        "shorter hiccup on a loaded machine only makes the bridge hold, and a stall the bridge "
        "sits for also stops modes",
    )
    stand_up_s: float = Field(
        default=1.5, gt=0.0, le=10.0, description="blend from the measured joints to the stance"
    )
    joint_state_wait_ms: float = Field(
        default=500.0,
        ge=0.0,
        description="at start, wait this long for the measured joints before standing up from "
        "the stance itself (servos with no read-back)",
    )
    on_expiry: Literal["neutral", "hold"] = Field(
        default="neutral",
        description="body pose once the command's TTL passes: back to neutral, or hold it",
    )
