"""The clock offset to the robot, from its clock queryable (served by the servo bridge)."""

from __future__ import annotations

from dataclasses import dataclass

from hyperpalm_runtime.bus import Bus
from hyperpalm_schemas import ClockReply, keys, now_ns


@dataclass(frozen=True)
class ClockSample:
    """One clock query: the robot's stamp minus the midpoint of our send and receive."""

    offset_ms: float
    rtt_ms: float


def probe_clock(bus: Bus, timeout_s: float = 0.5) -> ClockSample | None:
    """Ask the robot for its clock once; None if nothing answered within ``timeout_s``."""
    t0 = now_ns()
    reply = bus.query(keys.clock_query_key(bus.robot), ClockReply, timeout_s)
    t1 = now_ns()
    if reply is None:
        return None
    return ClockSample((reply.header.stamp_ns - (t0 + t1) / 2) / 1e6, (t1 - t0) / 1e6)
