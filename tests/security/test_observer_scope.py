"""What a watch-only link certificate may see: robot telemetry, never the operator's camera.

A service on the operator PC's router and one on the robot's loopback both publish at the
camera's rate; an observer peer dials the robot router over mutual TLS and subscribes to the
whole robot tree, as `hyperpalm echo 'hyperpalm/<robot>/**'` would.
"""

from __future__ import annotations

import collections
import contextlib
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import zenoh

from hyperpalm_runtime.settings import RuntimeSettings
from hyperpalm_runtime.testing import free_port, wait_for
from hyperpalm_runtime.zenoh_bus import ZenohBus
from hyperpalm_schemas import keys
from hyperpalm_schemas.control import ModeState
from hyperpalm_schemas.keys import Topic
from hyperpalm_tools.security.commands import link_config
from hyperpalm_tools.security.link_config import write_config
from hyperpalm_tools.security.loopback import LoopbackLink, sample_message, send_routed

pytestmark = pytest.mark.integration
ROBOT = "hp1"
ARRIVE_S = 20.0  # positive events, on a loaded 2-core machine
QUIET_S = 2.0  # the negative window, after every positive event has arrived
PERIOD_S = 1 / 30  # the hand camera's frame rate
OPERATOR_SERVICE, ROBOT_SERVICE = "camera", "servo_bridge"


def _plain(side: str) -> tuple[Topic[Any], ...]:
    return tuple(t for t in keys.TOPICS if t.side == side and not t.params)


OPERATOR_TOPICS = _plain("operator")
# the e-stop and its reset are events with side effects; the latch test covers them
ROBOT_TOPICS = tuple(t for t in _plain("robot") if t not in (keys.ESTOP, keys.ESTOP_RESET))


class KeyCounter:
    """How many messages arrived on each key, whatever their payload."""

    def __init__(self, bus: ZenohBus) -> None:
        self.lock = threading.Lock()
        self.counts: collections.Counter[str] = collections.Counter()
        bus.subscribe_raw(f"{keys.ROOT}/{ROBOT}/**", self._record)

    def _record(self, key: str, _payload: bytes) -> None:
        with self.lock:
            self.counts[key] += 1

    def snapshot(self) -> collections.Counter[str]:
        with self.lock:
            return collections.Counter(self.counts)


@contextlib.contextmanager
def pumping(bus: ZenohBus, topics: tuple[Topic[Any], ...], service: str) -> Iterator[None]:
    """Publish every topic and ``service``'s health at the camera's rate until the block ends."""
    stop = threading.Event()
    messages = [(t, sample_message(t, service)) for t in topics]
    health = sample_message(keys.HEALTH, service)

    def run() -> None:
        while not stop.wait(PERIOD_S):
            for topic, message in messages:
                bus.publish(topic, message)
            bus.publish(keys.HEALTH, health, service=service)

    thread = threading.Thread(target=run, name=f"pump-{service}", daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join(timeout=5.0)


@pytest.fixture
def operator_service(link: LoopbackLink, tmp_path: Path) -> Iterator[ZenohBus]:
    """A service on the operator PC's router, reaching the robot with the operator's identity."""
    pc_local = f"tcp/127.0.0.1:{free_port()}"
    conf, _ = link_config(
        "operator", link.certs.directory, "localhost", link.tls_port, local_listen=[pc_local]
    )
    pc_router = zenoh.open(
        zenoh.Config.from_file(str(write_config(tmp_path / "pc.json5", conf, "pc")))
    )
    bus = ZenohBus(RuntimeSettings(robot=ROBOT, zenoh_mode="client", zenoh_connect=[pc_local]))
    try:
        yield bus
    finally:
        bus.close()
        pc_router.close()


def _keys(topics: tuple[Topic[Any], ...], service: str) -> set[str]:
    return {t.key(ROBOT) for t in topics} | {keys.HEALTH.key(ROBOT, service=service)}


def test_observer_gets_robot_telemetry_but_no_operator_keys(
    link: LoopbackLink, operator_service: ZenohBus
) -> None:
    observer = link.open_bus(link.peer_config("observer"))
    try:
        seen_by_observer = KeyCounter(observer)
        seen_by_operator = KeyCounter(operator_service)
        robot_keys = _keys(ROBOT_TOPICS, ROBOT_SERVICE)
        operator_keys = _keys(OPERATOR_TOPICS, OPERATOR_SERVICE)
        t0 = time.monotonic()
        with (
            pumping(link.robot_side, ROBOT_TOPICS, ROBOT_SERVICE),
            pumping(operator_service, OPERATOR_TOPICS, OPERATOR_SERVICE),
        ):
            send_routed(observer, (keys.ESTOP,), "observer", ARRIVE_S)
            # every positive event first, so silence afterwards means the ACL, not slow routes
            assert wait_for(lambda: robot_keys <= set(seen_by_observer.snapshot()), ARRIVE_S)
            assert wait_for(lambda: robot_keys <= set(seen_by_operator.snapshot()), ARRIVE_S)
            estop = keys.ESTOP.key(ROBOT)
            assert wait_for(lambda: estop in link.received.keys_from("observer"), ARRIVE_S)
            # the operator's frames do reach the robot router, which could forward them
            reached = link.received.keys_from
            assert wait_for(lambda: operator_keys <= reached(OPERATOR_SERVICE), ARRIVE_S)
            time.sleep(QUIET_S)
            elapsed = time.monotonic() - t0
        got = seen_by_observer.snapshot()
        leaked = {k: n for k, n in got.items() if k in operator_keys}
        from_robot = sum(n for k, n in got.items() if k in robot_keys)
        print(
            f"observer in {elapsed:.1f} s: {from_robot} robot messages, "
            f"{got[keys.COLOR.key(ROBOT)]} camera/color frames, operator keys {leaked}"
        )
        assert leaked == {}
    finally:
        observer.close()


def test_observer_sees_robot_liveliness_only(
    link: LoopbackLink, operator_service: ZenohBus
) -> None:
    observer = link.open_bus(link.peer_config("observer"))
    robot_alive = keys.alive_key(ROBOT, ROBOT_SERVICE)
    operator_alive = keys.alive_key(ROBOT, OPERATOR_SERVICE)
    pattern = keys.alive_key(ROBOT, "x").rsplit("/", 1)[0] + "/*"
    try:
        link.robot_side.declare_token(robot_alive)
        operator_service.declare_token(operator_alive)
        assert wait_for(lambda: operator_alive in link.robot_side.alive(pattern), ARRIVE_S)
        assert wait_for(lambda: robot_alive in observer.alive(pattern), ARRIVE_S)
        assert observer.alive(pattern) == {robot_alive}
    finally:
        observer.close()


def test_observer_cannot_query_the_operator_mode(
    link: LoopbackLink, operator_service: ZenohBus
) -> None:
    """``modes/query`` answers with the operator's ModeState; an observer gets no reply."""
    query = keys.modes_query_key(ROBOT)
    operator_service.declare_queryable(query, lambda: sample_message(keys.MODE_STATE, "modes"))
    operator = link.open_bus(link.peer_config("operator"))
    observer = link.open_bus(link.peer_config("observer"))
    try:
        # the operator's reply proves the queryable is routed before the observer asks
        assert wait_for(lambda: operator.query(query, ModeState) is not None, ARRIVE_S)
        assert observer.query(query, ModeState, timeout_s=QUIET_S) is None
    finally:
        operator.close()
        observer.close()
