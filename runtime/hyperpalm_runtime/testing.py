"""Helpers for tests that use real Zenoh on loopback: a router on a free port, peer settings."""

from __future__ import annotations

import contextlib
import json
import os
import socket
import time
from collections.abc import Callable, Iterator

import zenoh

from hyperpalm_runtime.params import ParamServer
from hyperpalm_runtime.settings import RuntimeSettings
from hyperpalm_runtime.zenoh_bus import router_config
from hyperpalm_schemas import Header, ParamReply, ParamRequest, encode


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@contextlib.contextmanager
def loopback_router(port: int | None = None) -> Iterator[str]:
    """A Zenoh router in this process; yields its endpoint ``tcp/127.0.0.1:<port>``."""
    endpoint = f"tcp/127.0.0.1:{port or free_port()}"
    session = zenoh.open(router_config([endpoint]))
    try:
        yield endpoint
    finally:
        session.close()


def peer_settings(endpoint: str, robot: str = "hp1") -> RuntimeSettings:
    return RuntimeSettings(robot=robot, zenoh_connect=[endpoint])


def peer_env(endpoint: str, robot: str = "hp1") -> dict[str, str]:
    """Environment for a child process that should join the router at ``endpoint``."""
    return {
        **os.environ,
        "HYPERPALM_ZENOH_CONNECT": json.dumps([endpoint]),
        "HYPERPALM_ROBOT": robot,
    }


def wait_for(
    predicate: Callable[[], bool], timeout_s: float = 10.0, period_s: float = 0.05
) -> bool:
    """Poll ``predicate`` until it holds or the time is up; returns whether it held."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(period_s)
    return predicate()


def apply_set(server: ParamServer, name: str, value: object) -> ParamReply:
    """A live set as it reaches a service from the bus and as its runner applies it: queued by
    the Zenoh callback (nothing applies there), applied at the tick boundary; the reply."""
    got: list[ParamReply] = []
    request = ParamRequest(
        header=Header.make("operator", 1), name=name, value_json=json.dumps(value)
    )
    server.on_set(encode(request), got.append)
    assert not got, got  # nothing applies inside the Zenoh callback
    server.apply_pending()
    (reply,) = got
    return reply
