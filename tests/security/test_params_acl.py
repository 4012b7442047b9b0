"""Live parameter sets over the secure link: the operator identity may set the servo bridge's
limits (tighten only); a watch-only certificate can neither set nor read them."""

from __future__ import annotations

import threading
from collections.abc import Iterator

import pytest

from hyperpalm_runtime import ServiceRunner
from hyperpalm_runtime.params import ParamClient
from hyperpalm_runtime.testing import wait_for
from hyperpalm_tools.security.loopback import LoopbackLink as Link

pytestmark = pytest.mark.integration
ASK_S = 5.0  # a loaded 2-core machine


@pytest.fixture(scope="module")
def bridge(link: Link) -> Iterator[object]:
    """The servo bridge (dry-run driver) on the robot's loopback, serving its parameters."""
    pytest.importorskip("hyperpalm_servo_bridge")
    from hyperpalm_servo_bridge.service import ServoBridgeService
    from hyperpalm_servo_bridge.settings import ServoBridgeSettings

    svc = ServoBridgeService(link.robot_side, ServoBridgeSettings(driver="dry-run"))
    runner = ServiceRunner(svc)
    thread = threading.Thread(target=runner.run, daemon=True)
    thread.start()
    try:
        yield svc
    finally:
        runner.stop()
        thread.join(5)


def test_operator_sets_a_tighter_limit_over_the_link(link: Link, bridge: object) -> None:
    bus = link.open_bus(link.peer_config("operator"))
    try:
        client = ParamClient(bus, source="operator")
        assert wait_for(lambda: client.get("servo_bridge", timeout_s=1.0) is not None, 30)
        reply = client.set("servo_bridge", "max_speed_rps", 6.0, timeout_s=ASK_S)
        assert reply is not None and reply.ok, reply
        assert reply.values_json == {"max_speed_rps": "6.0"}
        looser = client.set("servo_bridge", "max_speed_rps", 7.0, timeout_s=ASK_S)
        assert looser is not None and not looser.ok and "only tighten" in looser.error
    finally:
        bus.close()


def test_observer_can_neither_set_nor_read_parameters(link: Link, bridge: object) -> None:
    from hyperpalm_servo_bridge.service import ServoBridgeService

    assert isinstance(bridge, ServoBridgeService)
    before = bridge.settings.watchdog_hold_ms
    bus = link.open_bus(link.peer_config("observer"))
    try:
        client = ParamClient(bus, source="observer")
        assert client.set("servo_bridge", "watchdog_hold_ms", 50.0, timeout_s=ASK_S) is None
        assert client.get("servo_bridge", timeout_s=ASK_S) is None
    finally:
        bus.close()
    assert bridge.settings.watchdog_hold_ms == before
