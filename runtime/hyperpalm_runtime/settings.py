"""Settings shared by every service: which robot, and how to reach Zenoh.

Values come from, highest first: keyword arguments, environment variables
(``HYPERPALM_*``), a TOML file named by ``HYPERPALM_CONFIG``, then defaults. Configuration is
strict (config_errors.py): an unknown name under a service's prefix or in its table, or a
missing file, is a ConfigError; ``as_config_error`` turns that and a bad value into one line
naming the setting.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal

from pydantic import BeforeValidator, Field, field_validator
from pydantic_settings import (
    BaseSettings,
    InitSettingsSource,
    NoDecode,
    PydanticBaseSettingsSource,
    SettingsConfigDict,
)

from hyperpalm_runtime.config_errors import (
    SETTINGS_CLASSES,
    check_environment,
    config_file,
    read_section,
)
from hyperpalm_schemas.keys import check_chunk


def text_list(value: Any) -> Any:
    """A list setting from the environment or TOML: a JSON list, or a plain string of
    comma-separated items (``tcp/10.0.0.2:7447`` is a list of one)."""
    if not isinstance(value, str):
        return value
    text = value.strip()
    if text.startswith("["):
        try:
            return json.loads(text)
        except json.JSONDecodeError as exc:
            msg = f"not a JSON list ({exc.msg}); or give items separated by commas"
            raise ValueError(msg) from None
    return [item.strip() for item in text.split(",") if item.strip()]


TextList = Annotated[list[str], NoDecode, BeforeValidator(text_list)]
"""``list[str]`` that also takes ``a,b`` or ``a`` as well as ``["a", "b"]``."""


class HyperpalmSettings(BaseSettings):
    """Base for all settings classes: env vars, then a TOML file section, then defaults."""

    model_config = SettingsConfigDict(env_prefix="HYPERPALM_", extra="ignore")
    toml_section: ClassVar[str] = "runtime"
    owned_env_prefixes: ClassVar[tuple[str, ...] | None] = None
    """Environment prefixes whose every variable must be a setting here; None: the class's own
    ``env_prefix`` (a service's), never the shared ``HYPERPALM_``."""

    @classmethod
    def __pydantic_init_subclass__(cls, **kwargs: Any) -> None:
        super().__pydantic_init_subclass__(**kwargs)
        SETTINGS_CLASSES[cls.__name__] = cls

    @classmethod
    def settings_customise_sources(
        cls,
        settings_cls: type[BaseSettings],
        init_settings: PydanticBaseSettingsSource,
        env_settings: PydanticBaseSettingsSource,
        dotenv_settings: PydanticBaseSettingsSource,
        file_secret_settings: PydanticBaseSettingsSource,
    ) -> tuple[PydanticBaseSettingsSource, ...]:
        check_environment(cls, os.environ)  # read on every construction: a typo never passes
        sources: list[PydanticBaseSettingsSource] = [init_settings, env_settings]
        path = config_file()
        if path is not None:
            sources.append(InitSettingsSource(settings_cls, read_section(path, cls)))
        return tuple(sources)


class RuntimeSettings(HyperpalmSettings):
    """How a service joins the bus. The default is a loopback peer with scouting off."""

    owned_env_prefixes = ("HYPERPALM_ZENOH_",)

    robot: str = Field(default="hp1", description="robot id, the second key chunk")
    zenoh_mode: Literal["peer", "client", "router"] = "peer"
    zenoh_connect: TextList = Field(
        default_factory=list, description="endpoints to connect to (JSON list or a,b)"
    )
    zenoh_listen: TextList = Field(
        default_factory=list, description="endpoints to listen on (JSON list or a,b)"
    )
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
    cpu_placement: Literal["auto", "off"] = Field(
        default="auto",
        description="auto: with two or more CPUs, the gesture service (the landmarker) runs on "
        "the last one and the camera, gait and servo bridge keep off it (placement.py); off: "
        "the scheduler decides",
    )

    @field_validator("robot")
    @classmethod
    def _robot_chunk(cls, v: str) -> str:
        return check_chunk(v)
