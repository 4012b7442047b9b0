"""Cost of the secure link on loopback: time to connect and route, and round-trip latency.

Baseline (same run): a plain-TCP peer on an open router. Compared: a plain-TCP peer on the
robot's link router (access control evaluated) and the operator over mutual TLS.

    .venv/bin/python tests/security/bench_link.py [--pings 300] [--connects 10]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path

from hyperpalm_runtime.settings import RuntimeSettings
from hyperpalm_runtime.testing import loopback_router, wait_for
from hyperpalm_runtime.zenoh_bus import ZenohBus
from hyperpalm_schemas import keys
from hyperpalm_tools.security.loopback import LoopbackLink, secure_loopback

ROBOT = "hp1"
CMD, ECHO = keys.BODY_COMMAND.key(ROBOT), keys.JOINT_STATES.key(ROBOT)


def connect_s(open_peer: Callable[[], ZenohBus]) -> float:
    """Seconds from opening a session until it sees the robot side's subscriber."""
    t0 = time.perf_counter()
    bus = open_peer()
    try:
        if not wait_for(lambda: bus.has_subscribers(CMD), 10.0, period_s=0.002):
            raise RuntimeError("no route within 10 s")
        return time.perf_counter() - t0
    finally:
        bus.close()


def round_trips_ms(peer: ZenohBus, pings: int) -> list[float]:
    """Peer puts on the command key; the robot side echoes it back on a telemetry key."""
    got = threading.Event()
    peer.subscribe_raw(ECHO, lambda _k, _p: got.set())
    wait_for(lambda: peer.has_subscribers(CMD), 10.0)
    out = []
    payload = bytes(64)
    for _ in range(pings):
        got.clear()
        t0 = time.perf_counter()
        peer.put_raw(CMD, payload)
        if got.wait(1.0):
            out.append((time.perf_counter() - t0) * 1e3)
    return out


def echo_on(robot_side: ZenohBus) -> None:
    robot_side.subscribe_raw(CMD, lambda _k, p: robot_side.put_raw(ECHO, p))


def summary(name: str, connects: list[float], rtts: list[float], base: float, pings: int) -> str:
    med = statistics.median(rtts)
    p99 = sorted(rtts)[int(0.99 * (len(rtts) - 1))]
    return (
        f"{name:<28} connect median {statistics.median(connects) * 1e3:7.1f} ms "
        f"max {max(connects) * 1e3:7.1f} ms | rtt median {med:6.3f} ms p99 {p99:6.3f} ms "
        f"({med / base:4.2f}x baseline) lost {pings - len(rtts)}/{pings}"
    )


def plain_baseline(n: int, pings: int) -> tuple[list[float], list[float]]:
    with loopback_router() as endpoint:
        robot_side = ZenohBus(
            RuntimeSettings(robot=ROBOT, zenoh_mode="client", zenoh_connect=[endpoint])
        )
        echo_on(robot_side)
        try:

            def peer() -> ZenohBus:
                return ZenohBus(RuntimeSettings(robot=ROBOT, zenoh_connect=[endpoint]))

            connects = [connect_s(peer) for _ in range(n)]
            bus = peer()
            rtts = round_trips_ms(bus, pings)
            bus.close()
            return connects, rtts
        finally:
            robot_side.close()


def secure_runs(
    link: LoopbackLink, n: int, pings: int
) -> dict[str, tuple[list[float], list[float]]]:
    echo_on(link.robot_side)
    local = RuntimeSettings(robot=ROBOT, zenoh_connect=[link.local_endpoint])
    operator_file = link.peer_config("operator")
    openers: dict[str, Callable[[], ZenohBus]] = {
        "link router, local tcp": lambda: ZenohBus(local),
        "link router, operator mTLS": lambda: link.open_bus(operator_file),
    }
    out = {}
    for name, opener in openers.items():
        connects = [connect_s(opener) for _ in range(n)]
        bus = opener()
        out[name] = (connects, round_trips_ms(bus, pings))
        bus.close()
    return out


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--pings", type=int, default=300)
    parser.add_argument("--connects", type=int, default=10)
    args = parser.parse_args()
    base_c, base_r = plain_baseline(args.connects, args.pings)
    base = statistics.median(base_r)
    print(summary("open router, tcp (baseline)", base_c, base_r, base, args.pings))
    with tempfile.TemporaryDirectory() as tmp, secure_loopback(Path(tmp), ROBOT) as link:
        for name, (c, r) in secure_runs(link, args.connects, args.pings).items():
            print(summary(name, c, r, base, args.pings))
