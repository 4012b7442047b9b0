"""Service health, sent by every service about once a second."""

from __future__ import annotations

from enum import StrEnum

from pydantic import Field

from hyperpalm_schemas.base import Message


class HealthStatus(StrEnum):
    OK = "ok"
    DEGRADED = "degraded"
    ERROR = "error"


class Health(Message):
    """How a service is doing: its loop rate and what it has dropped."""

    service: str = Field(min_length=1, max_length=64)
    status: HealthStatus
    detail: str = Field(default="", max_length=500)
    tick_hz: float = Field(default=0.0, ge=0.0)
    ticks: int = Field(default=0, ge=0)
    late_p50_ms: float = Field(default=0.0, ge=0.0, description="tick lateness vs deadline, p50")
    late_p99_ms: float = Field(default=0.0, ge=0.0, description="tick lateness vs deadline, p99")
    tick_p99_ms: float = Field(default=0.0, ge=0.0, description="time spent inside tick(), p99")
    malformed: int = Field(
        default=0, ge=0, description="messages dropped as undecodable or invalid"
    )
    published: int = Field(default=0, ge=0)
    cpu_s: float = Field(
        default=0.0, ge=0.0, description="process CPU time so far, with the processes it runs"
    )
    rss_mb: float = Field(default=0.0, ge=0.0)
