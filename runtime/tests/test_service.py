"""The service loop: fixed-rate ticks, health, clean stop, settings sources."""

from __future__ import annotations

import contextlib
import resource
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from hyperpalm_runtime import MemoryBus, RuntimeSettings, Service, ServiceRunner
from hyperpalm_runtime.service import health_message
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


class Slow(Service):
    """A fixed-rate service whose first scheduled tick is far beyond the test."""

    name = "slow"
    rate_hz = 0.01
    tick_on_input = True

    def __init__(self, bus: MemoryBus, pairs_only: bool = False) -> None:
        super().__init__(bus)
        self.events = bus.events(keys.ESTOP)
        self.pairs_only = pairs_only
        self.seen: list[str] = []

    def wants_early_tick(self) -> bool:
        return not self.pairs_only or len(self.events) >= 2

    def tick(self, now_ns: int) -> None:
        self.seen += [e.reason for e in self.events.drain()]


@contextlib.contextmanager
def running(svc: Service) -> Iterator[MemoryBus]:
    """The service in its runner on a thread, alive on its MemoryBus; stopped on exit."""
    runner = ServiceRunner(svc, health_period_s=1000.0)
    thread = threading.Thread(target=runner.run)
    thread.start()
    bus = svc.bus
    assert isinstance(bus, MemoryBus)
    try:
        assert wait_for(lambda: bool(bus.alive("hyperpalm/hp1/alive/*")), timeout_s=5)
        yield bus
    finally:
        runner.stop()
        thread.join(timeout=5)


def test_tick_on_input_ticks_between_scheduled_ticks_and_records_durations() -> None:
    svc = Slow(MemoryBus())
    with running(svc) as bus:
        bus.publish(keys.ESTOP, EStop(header=svc.header(), reason="now"))
        assert wait_for(lambda: svc.seen == ["now"], timeout_s=10)
    assert svc.stats.ticks == 0, "the first scheduled tick is 100 s away; input ticks are extra"
    assert len(svc.stats.durations_s) >= 1 and svc.stats.duration_ms(99.0) >= 0.0


def test_an_input_the_service_declines_waits_for_the_scheduled_tick() -> None:
    svc = Slow(MemoryBus(), pairs_only=True)
    with running(svc) as bus:
        bus.publish(keys.ESTOP, EStop(header=svc.header(), reason="a"))
        assert not wait_for(lambda: bool(svc.seen), timeout_s=0.3), "declined: no early tick"
        bus.publish(keys.ESTOP, EStop(header=svc.header(), reason="b"))
        assert wait_for(lambda: svc.seen == ["a", "b"], timeout_s=5)
    assert svc.stats.ticks == 0


def test_an_input_right_before_the_scheduled_tick_brings_that_tick_forward(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from hyperpalm_runtime import service

    monkeypatch.setattr(service, "EARLY_TICK_S", 1000.0)  # every input is "right before" it
    svc = Slow(MemoryBus())
    with running(svc) as bus:
        bus.publish(keys.ESTOP, EStop(header=svc.header(), reason="now"))
        assert wait_for(lambda: svc.seen == ["now"], timeout_s=10), "it must not wait 100 s"
    assert svc.stats.ticks == 1, "the scheduled tick itself, brought forward: no extra tick"
    assert svc.stats.jitter_ms(99.0) == 0.0, "a tick brought forward is not a late one"


class Hiccup(Service):
    """Ticks take no time, except those told to sleep."""

    name = "hiccup"
    rate_hz = 100.0

    def __init__(self, bus: MemoryBus) -> None:
        super().__init__(bus)
        self.sleep_s = 0.0

    def tick(self, now_ns: int) -> None:
        time.sleep(self.sleep_s)


def test_one_slow_tick_does_not_make_the_next_early_ticks_wait() -> None:
    svc = Hiccup(MemoryBus())
    runner = ServiceRunner(svc)
    for _ in range(20):
        runner._tick()
    svc.sleep_s = 0.2  # preempted once
    runner._tick()
    svc.sleep_s = 0.0
    runner._tick()
    assert runner.tick_cost_s() < 0.1, "one hiccup is not what a tick costs"
    svc.sleep_s = 0.2
    for _ in range(10):  # every tick slow now: that is what a tick costs
        runner._tick()
    assert runner.tick_cost_s() >= 0.2


class Parent(Service):
    """Runs one child process as part of its work."""

    name = "parent"
    rate_hz = 1.0

    def __init__(self, bus: MemoryBus, child: int) -> None:
        super().__init__(bus)
        self.child = child

    def tick(self, now_ns: int) -> None:
        pass

    def child_pids(self) -> list[int]:
        return [self.child]


def test_health_counts_the_cpu_of_the_processes_a_service_runs() -> None:
    burn = (
        "import sys, time\n"
        "t = time.process_time()\n"
        "while time.process_time() - t < 0.5: pass\n"
        "print('done', flush=True)\n"
        "time.sleep(60)\n"
    )
    child = subprocess.Popen([sys.executable, "-c", burn], stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout is not None and child.stdout.readline().strip() == "done"
        svc = Parent(MemoryBus(), child.pid)
        own = resource.getrusage(resource.RUSAGE_SELF)
        cpu_s = health_message(svc).cpu_s
        assert cpu_s - (own.ru_utime + own.ru_stime) >= 0.45
    finally:
        child.kill()
        child.wait()
    assert health_message(Parent(MemoryBus(), child.pid)).cpu_s < cpu_s  # gone: not counted
