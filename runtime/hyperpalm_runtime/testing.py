"""Helpers for tests that use real Zenoh on loopback: a router on a free port, peer settings."""

from __future__ import annotations

import contextlib
import json
import os
import socket
import time
from collections.abc import Callable, Iterator

import zenoh

from hyperpalm_runtime.settings import RuntimeSettings
from hyperpalm_runtime.zenoh_bus import router_config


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
