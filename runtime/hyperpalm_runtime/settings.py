"""Settings shared by every service: which robot, and how to reach Zenoh.

Values come from, highest first: keyword arguments, environment variables
(``HYPERPALM_*``), a TOML file named by ``HYPERPALM_CONFIG``, then defaults.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, ClassVar, Literal

from pydantic import Field, field_validator
from pydantic_settings import (
    BaseSettings,
    PydanticBaseSettingsSource,
    SettingsConfigDict,
    TomlConfigSettingsSource,
)

from hyperpalm_schemas.keys import check_chunk


class HyperpalmSettings(BaseSettings):
    """Base for all settings classes: env vars, then a TOML file section, then defaults."""

    model_config = SettingsConfigDict(env_prefix="HYPERPALM_", extra="ignore")
    toml_section: ClassVar[str] = "runtime"

    @classmethod
    def settings_customise_sources(
        cls,
        settings_cls: type[BaseSettings],
        init_settings: PydanticBaseSettingsSource,
        env_settings: PydanticBaseSettingsSource,
        dotenv_settings: PydanticBaseSettingsSource,
        file_secret_settings: PydanticBaseSettingsSource,
    ) -> tuple[PydanticBaseSettingsSource, ...]:
        sources: list[PydanticBaseSettingsSource] = [init_settings, env_settings]
        path = os.environ.get("HYPERPALM_CONFIG")
        if path and Path(path).is_file():
            sources.append(_TomlSection(settings_cls, Path(path), cls.toml_section))
        return tuple(sources)


class _TomlSection(TomlConfigSettingsSource):
    def __init__(self, settings_cls: type[BaseSettings], path: Path, section: str) -> None:
        super().__init__(settings_cls, toml_file=path)
        data: Any = self.toml_data
        self.toml_data = data.get(section, {}) if isinstance(data, dict) else {}
        self.init_kwargs = self.toml_data


class RuntimeSettings(HyperpalmSettings):
    """How a service joins the bus. The default is a loopback peer with scouting off."""

    robot: str = Field(default="hp1", description="robot id, the second key chunk")
    zenoh_mode: Literal["peer", "client", "router"] = "peer"
    zenoh_connect: list[str] = Field(default_factory=list, description="endpoints to connect to")
    zenoh_listen: list[str] = Field(default_factory=list, description="endpoints to listen on")
    zenoh_config: Path | None = Field(default=None, description="a zenoh JSON5 config file")
    zenoh_multicast: bool = Field(default=False, description="multicast scouting")
    health_period_s: float = Field(default=1.0, gt=0.0)
    log_level: str = "INFO"
    realtime: bool = Field(
        default=True, description="let loops that ask for it (gait, servo bridge) use SCHED_FIFO"
    )
    max_future_ms: float = Field(
        default=200.0,
        ge=0.0,
        le=5000.0,
        description="drop messages stamped further ahead of this clock (0: off); the operator "
        "PC and robot clocks must agree closer than this (NTP)",
    )
    switch_interval_ms: float = Field(
        default=1.0, gt=0.0, le=100.0, description="CPython GIL switch interval (default 5)"
    )

    @field_validator("robot")
    @classmethod
    def _robot_chunk(cls, v: str) -> str:
        return check_chunk(v)
