"""Live parameters: ask a service for its settings, or set one while it runs."""

from __future__ import annotations

from pydantic import Field, StrictBool

from hyperpalm_schemas.base import Message


class ParamRequest(Message):
    """A get (``name`` empty: every setting) or, on the set key, one new value."""

    name: str = Field(default="", max_length=64, description="a setting's name; '' on a get: all")
    value_json: str = Field(
        default="", max_length=4096, description="the new value as JSON text (a set only)"
    )


class ParamReply(Message):
    """The service's settings after the request, or why a set was refused (one line)."""

    service: str = Field(min_length=1, max_length=64)
    ok: StrictBool
    error: str = Field(default="", max_length=300)
    values_json: dict[str, str] = Field(
        default_factory=dict, description="name -> value as JSON text (the one asked, or all)"
    )
    live: tuple[str, ...] = Field(
        default=(), description="the settings this service takes at run time; others need a restart"
    )
