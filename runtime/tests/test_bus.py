"""The in-memory bus, the channels and key matching behave like the Zenoh bus."""

from __future__ import annotations

import threading

from hyperpalm_runtime import Fifo, Latest, LatestBySource, MemoryBus, key_matches
from hyperpalm_schemas import EStop, Header, Health, HealthStatus, keys, now_ns


def _estop(seq: int) -> EStop:
    return EStop(header=Header.make("t", seq), reason=f"r{seq}")


def test_latest_keeps_only_the_newest_value() -> None:
    chan: Latest[int] = Latest()
    for i in range(5):
        chan.push(i)
    assert chan.take() == 4
    assert chan.take() is None
    assert chan.peek() == 4
    assert chan.overwritten == 4


def test_fifo_keeps_order_and_drops_oldest_when_full() -> None:
    chan: Fifo[int] = Fifo(maxlen=3)
    for i in range(5):
        chan.push(i)
    assert chan.drain() == [2, 3, 4]
    assert chan.dropped == 2
    assert chan.drain() == []


def test_events_arrive_in_order_and_wake_the_loop() -> None:
    bus = MemoryBus()
    events = bus.events(keys.ESTOP)
    bus.wake.clear()
    for i in range(3):
        bus.publish(keys.ESTOP, _estop(i))
    assert bus.wake.is_set()
    assert [e.reason for e in events.drain()] == ["r0", "r1", "r2"]


def test_templated_topics_reach_pattern_subscribers() -> None:
    bus = MemoryBus()
    latest = bus.latest(keys.HEALTH)
    h = Health(header=Header.make("gait", 1), service="gait", status=HealthStatus.OK)
    bus.publish(keys.HEALTH, h, service="gait")
    got = latest.take()
    assert got is not None and got.service == "gait"
    assert bus.sent[-1][0] == "hyperpalm/hp1/health/gait"


def test_malformed_messages_are_counted_and_dropped() -> None:
    bus = MemoryBus()
    events = bus.events(keys.ESTOP)
    bus.put_raw(keys.ESTOP.key("hp1"), b"not a message")
    bus.publish(keys.ESTOP, _estop(1))
    assert bus.malformed == 1
    assert len(events.drain()) == 1


def test_a_message_stamped_in_the_future_is_dropped_and_counted() -> None:
    bus = MemoryBus(max_future_ms=200.0)
    events = bus.events(keys.ESTOP)
    ahead = Header(source="clock-ahead", seq=1, stamp_ns=now_ns() + 3_600 * 10**9)
    bus.publish(keys.ESTOP, EStop(header=ahead))
    slightly = Header(source="ntp-jitter", seq=1, stamp_ns=now_ns() + 50_000_000)
    bus.publish(keys.ESTOP, EStop(header=slightly))
    assert [e.header.source for e in events.drain()] == ["ntp-jitter"]
    assert bus.future == 1 and bus.malformed == 1


def test_latest_by_source_keeps_a_slot_per_sender_so_a_flood_cannot_starve_another() -> None:
    chan: LatestBySource[tuple[str, int]] = LatestBySource(lambda v: v[0], max_sources=4)
    chan.push(("holder", 1))
    for i in range(5000):
        chan.push(("flooder", i))
    got = chan.take_all()
    assert got == {"holder": ("holder", 1), "flooder": ("flooder", 4999)}
    assert chan.take_all() == {}
    assert chan.overwritten == 4999


def test_latest_by_source_never_evicts_the_pinned_sender() -> None:
    chan: LatestBySource[tuple[str, int]] = LatestBySource(lambda v: v[0], max_sources=3)
    chan.push(("holder", 1))
    chan.pin("holder")
    for i in range(100):  # a sender rotating names to push the holder out
        chan.push((f"name{i}", i))
    got = chan.take_all()
    assert "holder" in got and len(got) == 3 and chan.evicted == 98


def test_a_message_of_the_wrong_type_on_a_key_is_dropped() -> None:
    bus = MemoryBus()
    events = bus.events(keys.ESTOP)
    h = Health(header=Header.make("x", 1), service="x", status=HealthStatus.OK)
    bus.put_raw(keys.ESTOP.key("hp1"), __import__("hyperpalm_schemas").encode(h))
    assert bus.malformed == 1 and events.drain() == []


def test_key_matching() -> None:
    assert key_matches("a/*/c", "a/b/c")
    assert not key_matches("a/*/c", "a/b/d/c")
    assert key_matches("a/**", "a/b/d/c")
    assert key_matches("a/**/c", "a/c")
    assert not key_matches("a/b", "a/b/c")


def test_channels_are_thread_safe() -> None:
    chan: Fifo[int] = Fifo(maxlen=100_000)

    def produce() -> None:
        for i in range(10_000):
            chan.push(i)

    threads = [threading.Thread(target=produce) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(chan.drain()) == 40_000
