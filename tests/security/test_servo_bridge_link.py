"""End to end on the secure link: the servo bridge's e-stop latch against link identities."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator

import pytest

from hyperpalm_runtime.settings import RuntimeSettings
from hyperpalm_runtime.zenoh_bus import ZenohBus
from hyperpalm_schemas import EStopReset, Header, keys
from hyperpalm_tools.security.loopback import LoopbackLink, send_routed

service = pytest.importorskip("hyperpalm_servo_bridge.service")
settings_mod = pytest.importorskip("hyperpalm_servo_bridge.settings")

pytestmark = pytest.mark.integration
SETTLE_S = 0.5
TIMEOUT_S = 5.0


@pytest.fixture
def bridge(link: LoopbackLink) -> Iterator[object]:
    """The servo bridge (dry-run driver) as a local robot service behind the link router."""
    bus = ZenohBus(
        RuntimeSettings(robot=link.robot, zenoh_mode="client", zenoh_connect=[link.local_endpoint])
    )
    svc = service.ServoBridgeService(bus, settings_mod.ServoBridgeSettings(driver="dry-run"))
    try:
        yield svc
    finally:
        svc.close()
        bus.close()


def _run(svc: object, until: Callable[[], bool], seconds: float) -> bool:
    """Tick the bridge at ~100 Hz until ``until`` holds or ``seconds`` pass."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        svc.tick(time.time_ns())  # type: ignore[attr-defined]
        if until():
            return True
        time.sleep(0.01)
    return until()


def _reset(bus: ZenohBus, latch_id: str, chain: object) -> bool:
    """Send a confirmed reset naming ``latch_id`` (again each call: the first put after open
    can be lost); whether the latch is clear."""
    header = Header.make("reset-sender", 1)
    bus.publish(keys.ESTOP_RESET, EStopReset(header=header, confirm=True, latch_id=latch_id))
    return not chain.estopped  # type: ignore[attr-defined]


def test_unauthorised_reset_never_clears_the_latch(link: LoopbackLink, bridge: object) -> None:
    chain = bridge.chain  # type: ignore[attr-defined]
    observer = link.open_bus(link.peer_config("observer"))
    operator = link.open_bus(link.peer_config("operator"))
    safety = observer.events(keys.SAFETY_STATE)
    try:
        send_routed(observer, (keys.ESTOP,), "observer")
        assert _run(bridge, lambda: chain.estopped, TIMEOUT_S)

        # Even naming the right latch, the observer's reset never reaches the bridge: the ACL.
        assert not _run(bridge, lambda: _reset(observer, chain.latch_id, chain), SETTLE_S)
        # the observer still sees the robot's safety telemetry, latched
        assert _run(bridge, lambda: any(s.estopped for s in safety.drain()), TIMEOUT_S)

        assert _run(bridge, lambda: _reset(operator, chain.latch_id, chain), TIMEOUT_S)
    finally:
        observer.close()
        operator.close()
