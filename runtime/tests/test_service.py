"""The service loop: fixed-rate ticks, health, clean stop, settings sources."""

from __future__ import annotations

import threading
from pathlib import Path

import pytest

from hyperpalm_runtime import MemoryBus, RuntimeSettings, Service, ServiceRunner
from hyperpalm_runtime.testing import wait_for
from hyperpalm_schemas import EStop, keys


class Counter(Service):
    name = "counter"
    rate_hz = 200.0

    def __init__(self, bus: MemoryBus) -> None:
        super().__init__(bus)
        self.ticks = 0
        self.closed = False
        self.events = bus.events(keys.ESTOP)

    def tick(self, now_ns: int) -> None:
        self.ticks += 1
        if self.ticks == 3:
            raise RuntimeError("a failing tick must not stop the service")
        for e in self.events.drain():
            self.bus.publish(keys.ESTOP, EStop(header=self.header(), reason="echo:" + e.reason))

    def close(self) -> None:
        self.closed = True


def test_runner_ticks_publishes_health_and_stops_cleanly() -> None:
    bus = MemoryBus()
    svc = Counter(bus)
    runner = ServiceRunner(svc, health_period_s=0.01)
    thread = threading.Thread(target=runner.run)
    thread.start()
    try:
        assert wait_for(lambda: svc.ticks >= 20, timeout_s=5)
    finally:
        runner.stop()
        thread.join(timeout=2)
    assert not thread.is_alive()
    assert svc.closed
    assert bus.messages(keys.HEALTH), "health is published"
    assert bus.alive("hyperpalm/hp1/alive/*") == {"hyperpalm/hp1/alive/counter"}


def test_header_sequence_numbers_increase() -> None:
    svc = Counter(MemoryBus())
    seqs = [svc.header().seq for _ in range(3)]
    assert seqs == [1, 2, 3]


def test_settings_from_env_and_toml(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    cfg = tmp_path / "hyperpalm.toml"
    cfg.write_text('[runtime]\nrobot = "dog7"\nzenoh_mode = "client"\n')
    monkeypatch.setenv("HYPERPALM_CONFIG", str(cfg))
    assert RuntimeSettings().robot == "dog7"
    monkeypatch.setenv("HYPERPALM_ROBOT", "dog8")
    s = RuntimeSettings()
    assert (s.robot, s.zenoh_mode) == ("dog8", "client")
    monkeypatch.setenv("HYPERPALM_ROBOT", "bad/robot")
    with pytest.raises(ValueError):
        RuntimeSettings()


class Gated(Service):
    """A fixed-rate service with a scheduled tick far beyond the test; some inputs wake it."""

    name = "gated"
    rate_hz = 0.01
    tick_on_input = True

    def __init__(self, bus: MemoryBus) -> None:
        super().__init__(bus)
        self.events = bus.events(keys.ESTOP)
        self.seen: list[str] = []

    def wants_early_tick(self) -> bool:
        return len(self.events) >= 2  # act on pairs only

    def tick(self, now_ns: int) -> None:
        self.seen += [e.reason for e in self.events.drain()]


def test_an_input_the_service_declines_waits_for_the_scheduled_tick() -> None:
    bus = MemoryBus()
    svc = Gated(bus)
    runner = ServiceRunner(svc, health_period_s=1000.0)
    thread = threading.Thread(target=runner.run)
    thread.start()
    try:
        assert wait_for(lambda: bool(bus.alive("hyperpalm/hp1/alive/*")), timeout_s=5)
        bus.publish(keys.ESTOP, EStop(header=svc.header(), reason="a"))
        assert not wait_for(lambda: bool(svc.seen), timeout_s=0.3), "declined: no early tick"
        bus.publish(keys.ESTOP, EStop(header=svc.header(), reason="b"))
        assert wait_for(lambda: svc.seen == ["a", "b"], timeout_s=5)
    finally:
        runner.stop()
        thread.join(timeout=5)
    assert svc.stats.ticks == 0
