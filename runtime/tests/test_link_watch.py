"""A session that cannot reach its router says so within seconds and keeps on trying."""

from __future__ import annotations

import logging
import threading

import pytest
import zenoh

from hyperpalm_runtime.settings import RuntimeSettings
from hyperpalm_runtime.testing import free_port, loopback_router, wait_for
from hyperpalm_runtime.zenoh_bus import LINK_WARN_AFTER_S, ZenohBus, open_session


def warned(caplog: pytest.LogCaptureFixture, text: str) -> bool:
    return any(text in r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING)


def test_a_peer_warns_then_joins_the_router_when_it_comes(
    caplog: pytest.LogCaptureFixture,
) -> None:
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    caplog.set_level(logging.INFO, logger="hyperpalm.zenoh")
    bus = ZenohBus(RuntimeSettings(zenoh_connect=[endpoint]))
    try:
        assert bus._watch is not None
        assert wait_for(lambda: warned(caplog, f"cannot reach a router at {endpoint}"), 20.0)
        assert not bus._watch.linked()
        with loopback_router(port):
            assert wait_for(lambda: bus._watch is not None and bus._watch.connected is True, 20.0)
            assert any("reached the router" in r.getMessage() for r in caplog.records)
        assert wait_for(lambda: warned(caplog, f"lost the link to {endpoint}"), 20.0)
    finally:
        bus.close()


def test_a_linked_peer_says_nothing(caplog: pytest.LogCaptureFixture) -> None:
    with loopback_router() as endpoint:
        bus = ZenohBus(RuntimeSettings(zenoh_connect=[endpoint]))
        try:
            assert wait_for(lambda: bus._watch is not None and bus._watch.connected is True, 20.0)
            threading.Event().wait(LINK_WARN_AFTER_S + 0.5)
            assert not warned(caplog, "cannot reach")
        finally:
            bus.close()


def test_a_client_retries_its_open_until_the_router_answers(
    caplog: pytest.LogCaptureFixture,
) -> None:
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    settings = RuntimeSettings(zenoh_mode="client", zenoh_connect=[endpoint])
    opened: list[zenoh.Session] = []
    stop = threading.Event()
    opener = threading.Thread(target=lambda: opened.append(open_session(settings, stop)))
    opener.start()
    try:
        assert wait_for(lambda: warned(caplog, f"cannot reach a router at {endpoint}"), 20.0)
        assert not opened
        with loopback_router(port):
            opener.join(20.0)
            assert opened, "the client did not open once the router was up"
            assert list(opened[0].info.routers_zid())
            opened[0].close()
    finally:
        stop.set()
        opener.join(5.0)


def test_a_stopped_client_gives_up() -> None:
    settings = RuntimeSettings(zenoh_mode="client", zenoh_connect=[f"tcp/127.0.0.1:{free_port()}"])
    stop = threading.Event()
    stop.set()
    with pytest.raises(zenoh.ZError):
        open_session(settings, stop)
