"""Pose service settings (env HYPERPALM_POSE_*, TOML section [pose])."""

from __future__ import annotations

from typing import Literal

from pydantic import Field
from pydantic_settings import SettingsConfigDict

from hyperpalm_runtime.settings import HyperpalmSettings


class PoseSettings(HyperpalmSettings):
    """Which estimator to run and how long to keep depth frames waiting for their landmarks."""

    model_config = SettingsConfigDict(env_prefix="HYPERPALM_POSE_", extra="ignore")
    toml_section = "pose"

    method: Literal["robust", "paper"] = "robust"
    depth_buffer: int = Field(default=8, ge=1, le=64, description="recent depth frames kept by seq")
    lost_after_s: float = Field(default=0.5, gt=0.0, description="reset the track after this gap")
    palm_length_m: float = Field(
        default=0.0,
        ge=0.0,
        le=0.2,
        description="the operator's wrist to middle knuckle, for the no-depth path (0: "
        "MediaPipe's own metric estimate)",
    )
