"""Console settings: where the page is served, to whom, and how often it is refreshed."""

from __future__ import annotations

from pathlib import Path

from pydantic import Field, field_validator, model_validator
from pydantic_settings import SettingsConfigDict

from hyperpalm_console.access import canonical_host, is_loopback
from hyperpalm_runtime.settings import HyperpalmSettings, TextList


class ConsoleSettings(HyperpalmSettings):
    """``HYPERPALM_CONSOLE_*`` or the ``[console]`` TOML section."""

    model_config = SettingsConfigDict(env_prefix="HYPERPALM_CONSOLE_", extra="ignore")
    toml_section = "console"

    host: str = Field(
        default="127.0.0.1", description="bind address; one that is not loopback needs allow_remote"
    )
    allow_remote: bool = Field(
        default=False,
        description="let host be a non-loopback address (0.0.0.0, a LAN IP): whoever reaches "
        "the page can use its buttons",
    )
    allowed_hosts: TextList = Field(
        default_factory=list,
        description="names or addresses (no port) the page may be opened by, besides 127.0.0.1, "
        "localhost and [::1] (JSON list or a,b)",
    )
    port: int = Field(default=8080, ge=0, le=65535, description="0 picks a free port")
    # What the open page costs the pipeline on a 2-core operator PC (hyperpalm bench --console,
    # 40-60 s each, load 5-9): at 15 Hz / 12 fps Chromium took 49-55 % of a core and 14-26 % of
    # the hand frames were dropped; at 8 / 8, 43 % and 0.9 %; at 4 / 4, 25 % and 0.3 %.
    state_hz: float = Field(default=8.0, gt=0.0, le=30.0, description="state pushes per second")
    video_fps: float = Field(default=8.0, gt=0.0, le=30.0, description="frames/s per camera")
    jpeg_quality: int = Field(default=70, ge=10, le=95, description="hand camera re-encoding")
    max_video_width: int = Field(default=640, ge=64, le=4096, description="downscale wider frames")
    overlay_wait_ms: float = Field(
        default=150.0, ge=0.0, le=1000.0, description="hold a hand frame for its landmarks"
    )
    nice: int = Field(
        default=10,
        ge=-20,
        le=19,
        description="added to the process's niceness at start (as nice -n): the console's "
        "encoding and serving yield to the camera-to-joints path",
    )
    alive_period_s: float = Field(default=1.0, gt=0.0, description="liveliness poll period")
    stale_s: float = Field(default=2.5, gt=0.0, description="silent this long: shown as stale")
    params_period_s: float = Field(
        default=2.0, gt=0.0, description="re-read the live settings panel this often"
    )
    params_file: Path | None = Field(
        default=None,
        description="where the panel saves live settings; default $HYPERPALM_CONFIG, else "
        "hyperpalm.toml",
    )

    @field_validator("allowed_hosts")
    @classmethod
    def _canonical_hosts(cls, v: list[str]) -> list[str]:
        return [canonical_host(h) for h in v]

    @model_validator(mode="after")
    def _loopback_unless_remote_allowed(self) -> ConsoleSettings:
        # The page stops and re-arms the robot: serving it beyond this machine is a decision.
        if not self.allow_remote and not is_loopback(self.host):
            raise ValueError(
                f"console host {self.host!r} is not a loopback address; set allow_remote=true "
                "(HYPERPALM_CONSOLE_ALLOW_REMOTE=1) to serve the page to other machines"
            )
        return self
