"""Modes service numbers, each with a baseline measured in the same run.

    python services/modes/bench/bench_modes.py [--ticks 5000] [--cycles 30]

1. CPU per tick while active, a fresh gesture+pose every tick (MemoryBus), against encoding and
   publishing one BodyCommand alone.
2. Close -> stop latency over Zenoh on loopback (router + two peers, the service ticking at
   50 Hz in its runner): from putting the Close gesture to receiving its stop command, against
   one plain put -> receive hop on the same router.
"""

from __future__ import annotations

import argparse
import statistics
import threading
import time

from hyperpalm_modes.service import ModesService
from hyperpalm_modes.settings import ModesSettings
from hyperpalm_modes.testing import TICK_NS, L, Rig, gesture_msg, pose_msg
from hyperpalm_runtime.service import ServiceRunner
from hyperpalm_runtime.testing import loopback_router, peer_settings, wait_for
from hyperpalm_schemas import (
    BodyCommand,
    GestureLabel,
    Header,
    ModePhase,
    SafetyLayer,
    SafetyState,
    encode,
    keys,
)


def tick_us(n: int, **settings: float) -> float:
    """Mean µs per 20 ms tick while driving, a fresh encoded gesture+pose each tick."""
    rig = Rig.make(**settings)
    rig.engage()  # armed with One, engaged with Open, as an operator would
    frames = []
    for i in range(n):
        t = rig.now + i * TICK_NS
        pos = (0.05 * (i % 7) / 7, -0.03, 0.45)
        seq = rig.seq + i + 1
        frames.append((encode(gesture_msg(seq, L.OPEN, t, t - 10_000_000)),
                       encode(pose_msg(seq, t, t - 10_000_000, pos))))  # fmt: skip
    gkey, pkey = keys.GESTURE.key("hp1"), keys.HAND_POSE.key("hp1")
    start = time.perf_counter()
    for g_raw, p_raw in frames:  # inputs arrive encoded, as from the network
        rig.bus.sent.clear()  # what the last tick sent stays for the check below
        rig.bus.put_raw(gkey, g_raw)
        rig.bus.put_raw(pkey, p_raw)
        rig.tick()
    took_us = (time.perf_counter() - start) / n * 1e6
    assert rig.phase is ModePhase.ACTIVE, rig.phase
    last = rig.bus.messages(keys.BODY_COMMAND)
    assert last and not last[-1].stop, "the last tick should still be driving"
    return took_us


def bench_tick(n: int) -> None:
    with_path = tick_us(n)
    without = tick_us(n, lookahead_s=0.0)
    rig = Rig.make()
    t0 = rig.now
    cmd = BodyCommand(header=Header(source="b", seq=1, stamp_ns=t0), ttl_ms=200, vx_mps=0.1)
    start = time.perf_counter()
    for _ in range(n):
        rig.bus.put_raw(keys.BODY_COMMAND.key("hp1"), encode(cmd))
        rig.bus.sent.clear()
    base_us = (time.perf_counter() - start) / n * 1e6
    print(f"tick while active (decode gesture+pose, map, encode command): {without:.1f} µs")
    print(
        f"  with the lookahead path inline (the service runs it on its own thread every "
        f"preview_period_s): {with_path:.1f} µs"
    )
    print(f"baseline, encode + publish one BodyCommand: {base_us:.1f} µs")
    print(f"ratio: {without / base_us:.1f}x")


def bench_close_latency(cycles: int) -> None:
    from hyperpalm_runtime.zenoh_bus import ZenohBus

    with loopback_router() as ep:
        svc_bus, player = ZenohBus(peer_settings(ep)), ZenohBus(peer_settings(ep))
        got: dict[int, int] = {}
        echo: dict[int, int] = {}

        def on_cmd(_key: str, payload: bytes) -> None:
            from hyperpalm_schemas import decode

            c = decode(payload, BodyCommand)
            if c.stop and c.header.origin_stamp_ns not in got:
                got[c.header.origin_stamp_ns] = time.perf_counter_ns()

        player.subscribe_raw(keys.BODY_COMMAND.key("hp1"), on_cmd)
        player.subscribe_raw(
            "hyperpalm/hp1/bench/echo",
            lambda _k, p: echo.setdefault(int(p), time.perf_counter_ns()),
        )
        svc = ModesService(svc_bus, ModesSettings(confirm_frames=1))
        assert wait_for(lambda: player.has_subscribers(keys.GESTURE.key("hp1")), 10)
        assert wait_for(lambda: player.has_subscribers("hyperpalm/hp1/bench/echo"), 10)
        runner = ServiceRunner(svc)
        th = threading.Thread(target=runner.run, daemon=True)
        th.start()
        seq = 0

        def frame(label: GestureLabel) -> int:
            nonlocal seq
            seq += 1
            now = time.time_ns()
            # The servo bridge's report: modes engages only on a robot that says it is ready.
            player.publish(
                keys.SAFETY_STATE,
                SafetyState(
                    header=Header(source="servo_bridge", seq=seq, stamp_ns=now),
                    estopped=False, torque_enabled=True, layer=SafetyLayer.NONE,
                    lease_holder="gait",
                ),
            )  # fmt: skip
            player.publish(keys.GESTURE, gesture_msg(seq, label, now, now))
            player.publish(keys.HAND_POSE, pose_msg(seq, now, now))
            return now

        lat, hop = [], []
        for i in range(cycles):
            for label in (L.ONE, L.OPEN, L.OPEN):
                frame(label)
                time.sleep(0.033)
            time.sleep(0.013 * (i % 3))  # spread the Close over the tick phase
            t_send = time.perf_counter_ns()
            origin = frame(L.CLOSE)
            if wait_for(lambda o=origin: o in got, 2.0, 0.001):
                lat.append((got[origin] - t_send) / 1e6)
            t_put = time.perf_counter_ns()
            player.put_raw("hyperpalm/hp1/bench/echo", str(i).encode())
            if wait_for(lambda i=i: i in echo, 2.0, 0.001):
                hop.append((echo[i] - t_put) / 1e6)
            time.sleep(0.05)
        runner.stop()
        th.join(5)
        player.close()
        svc_bus.close()
    med, p90 = statistics.median(lat), statistics.quantiles(lat, n=10)[-1]
    hop_med = statistics.median(hop)
    print(f"Close -> stop over Zenoh ({len(lat)}/{cycles} cycles): median {med:.1f} ms, ", end="")
    print(f"p90 {p90:.1f} ms, max {max(lat):.1f} ms")
    print(f"baseline, one put -> receive hop: median {hop_med:.2f} ms, max {max(hop):.2f} ms")
    print(f"ratio (medians): {med / hop_med:.1f}x")


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--ticks", type=int, default=5000)
    p.add_argument("--cycles", type=int, default=30)
    a = p.parse_args()
    bench_tick(a.ticks)
    bench_close_latency(a.cycles)


if __name__ == "__main__":
    main()
