"""Every service, built and run through its manifest on a MemoryBus, does what the manifest says.

It ticks, reports health under its name, holds its liveliness token, subscribes to exactly the
topics it declares, publishes only the topics it declares, serves and asks only the declared
queryables, and stops cleanly. Inputs are one sample message on each subscribed topic.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import pytest

from hyperpalm_runtime import manifest
from hyperpalm_runtime.bus import MemoryBus, RawHandler
from hyperpalm_runtime.manifest import ServiceManifest
from hyperpalm_runtime.service import ServiceRunner
from hyperpalm_schemas import Message, keys
from hyperpalm_schemas.samples import examples
from hyperpalm_tools import key_table

ROOT = Path(__file__).resolve().parent.parent
MANIFESTS = manifest.installed()
SAMPLES = {type(msg): msg for msg in examples()}
M = TypeVar("M", bound=Message)


class WatchedBus(MemoryBus):
    """A MemoryBus that also keeps what was subscribed, served, asked, and sent by whom."""

    def __init__(self) -> None:
        super().__init__("hp1")
        self.patterns: list[str] = []
        self.served: list[str] = []
        self.asked: list[str] = []
        self.feeding = False
        self.by_service: list[str] = []
        self._lock = threading.Lock()

    def subscribe_raw(self, pattern: str, handler: RawHandler) -> None:
        self.patterns.append(pattern)
        super().subscribe_raw(pattern, handler)

    def declare_queryable(self, key: str, reply: Callable[[], Message]) -> None:
        self.served.append(key)
        super().declare_queryable(key, reply)

    def query(self, key: str, expected: type[M], timeout_s: float = 1.0) -> M | None:
        self.asked.append(key)
        return super().query(key, expected, timeout_s)

    def put_raw(self, key: str, payload: bytes) -> None:
        with self._lock:
            if not (self.feeding and threading.current_thread() is threading.main_thread()):
                self.by_service.append(key)
        super().put_raw(key, payload)


def test_every_workspace_service_has_a_manifest() -> None:
    services = {p.parent.name for p in ROOT.glob("services/*/pyproject.toml")}
    assert {m.module.removeprefix("hyperpalm_") for m in MANIFESTS} == services
    assert len({m.name for m in MANIFESTS}) == len(MANIFESTS)


@pytest.mark.parametrize("m", MANIFESTS, ids=lambda m: m.name)
def test_the_service_runs_as_its_manifest_says(
    m: ServiceManifest, caplog: pytest.LogCaptureFixture
) -> None:
    bus = WatchedBus()
    robot = bus.robot
    svc = m.build(bus, **m.fake)
    assert svc.name == m.name
    runner = ServiceRunner(svc, health_period_s=0.05)
    caplog.set_level(logging.ERROR, logger="hyperpalm")
    thread = threading.Thread(target=runner.run, name=f"conformance-{m.name}")
    thread.start()
    try:
        bus.feeding = True
        for topic in m.subscribes:
            bus.publish(topic, SAMPLES[topic.message], **{p: "sample" for p in topic.params})
        bus.feeding = False
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and (svc.stats.ticks < 5 or len(health(bus, m)) < 2):
            time.sleep(0.02)
    finally:
        runner.stop()
        thread.join(timeout=15)
    assert not thread.is_alive(), f"{m.name} did not stop"
    assert svc.stats.ticks >= 5, f"{m.name} ticked {svc.stats.ticks} times"
    assert health(bus, m), f"{m.name} reported no health"
    assert bus.alive(keys.alive_key(robot, m.name))
    errors = [r.getMessage() for r in caplog.records if r.levelno >= logging.ERROR]
    assert not errors, errors

    declared = {t.pattern(robot) for t in m.subscribes}
    assert set(bus.patterns) == declared, "subscriptions differ from the manifest"
    own_health = keys.HEALTH.key(robot, service=m.name)
    undeclared: set[str] = set()
    for key in bus.by_service:
        sent_on = keys.topic_for_key(robot, key)
        if key != own_health and (sent_on is None or sent_on not in m.publishes):
            undeclared.add(key)
    assert not undeclared, f"{m.name} published undeclared keys"
    assert set(bus.served) <= {f"{keys.ROOT}/{robot}/{q}" for q in m.serves}
    assert set(bus.asked) <= {f"{keys.ROOT}/{robot}/{q}" for q in m.asks}


def health(bus: MemoryBus, m: ServiceManifest) -> list[bytes]:
    key = keys.HEALTH.key(bus.robot, service=m.name)
    return [p for k, p in bus.sent if k == key]


def test_the_readme_key_table_is_the_manifests() -> None:
    readme = (ROOT / "README.md").read_text()
    assert key_table.in_text(readme) == key_table.block(MANIFESTS), (
        "README key table is stale: paste `hyperpalm keys --markdown` into it"
    )


def test_every_topic_has_a_publisher_and_a_reader() -> None:
    for topic in keys.TOPICS:
        implied = topic in (keys.HEALTH, keys.PARAMS_CHANGED)  # every service's runner
        assert any(topic in m.publishes for m in MANIFESTS) or implied, topic.name
        assert any(topic in m.subscribes for m in MANIFESTS), topic.name
