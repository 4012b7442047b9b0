"""Soak: the whole pipeline on the demo's replayed hand session for a while; print the numbers.

camera (demo: a scripted session from real photos, looping) -> gesture -> pose -> modes -> gait
-> servo bridge (MuJoCo) on the fault rig's two routers. Measures, per minute: RSS of every
service (Health.rss_mb), end-to-end latency camera frame -> joint targets (backlog would show
as a rising trend), Health counters; sends an e-stop every ``--estop-period`` s and checks each
one latches (then resets it); counts every message the bridge published (one sequence counter
spans its keys) and reports gaps.

    python tests/faults/soak.py [--duration 600] [--estop-period 20] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import threading
import time
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from rig import ROBOT, rig

from hyperpalm_runtime.testing import wait_for
from hyperpalm_schemas import (
    BodyCommand,
    DecodeError,
    EStop,
    EStopReset,
    HandPose,
    Header,
    Health,
    JointTargets,
    Message,
    SafetyState,
    decode,
    keys,
)

SERVICES = ("camera", "gesture", "pose", "modes", "gait", "servo_bridge")
BRIDGE_KEYS = (keys.JOINT_STATES, keys.BODY_STATE, keys.SAFETY_STATE)


@dataclass
class Soak:
    duration_s: float
    rss_mb: dict[str, list[tuple[float, float]]] = field(default_factory=lambda: defaultdict(list))
    health: dict[str, Health] = field(default_factory=dict)
    latency_ms: list[tuple[float, float]] = field(default_factory=list)
    pose_latency_ms: list[tuple[float, float]] = field(default_factory=list)
    """Camera frame -> hand pose: every frame, whether or not modes is driving."""
    bridge_seqs: list[int] = field(default_factory=list)
    seq_topics: dict[int, list[str]] = field(default_factory=lambda: defaultdict(list))
    estops_sent: int = 0
    estops_latched: int = 0
    latch_ms: list[float] = field(default_factory=list)
    resets_cleared: int = 0
    active_commands: int = 0
    lock: threading.Lock = field(default_factory=threading.Lock)
    t0: float = field(default_factory=time.monotonic)

    def t(self) -> float:
        return time.monotonic() - self.t0


def watch(s: Soak, r) -> None:  # type: ignore[no-untyped-def]
    def on_health(_k: str, p: bytes) -> None:
        try:
            h = decode(p, Health)
        except DecodeError:
            return
        with s.lock:
            s.health[h.service] = h
            s.rss_mb[h.service].append((s.t(), h.rss_mb))

    def on_targets(_k: str, p: bytes) -> None:
        now = time.time_ns()
        m = decode(p, JointTargets)
        if m.header.origin_stamp_ns:
            with s.lock:
                s.latency_ms.append((s.t(), (now - m.header.origin_stamp_ns) / 1e6))

    def on_pose(_k: str, p: bytes) -> None:
        now = time.time_ns()
        m = decode(p, HandPose)
        if m.header.origin_stamp_ns:
            with s.lock:
                s.pose_latency_ms.append((s.t(), (now - m.header.origin_stamp_ns) / 1e6))

    def on_bridge(topic: keys.Topic[Message]):  # type: ignore[no-untyped-def]
        def handler(_k: str, p: bytes) -> None:
            h = decode(p, topic.message).header
            if h.source == "servo_bridge":
                with s.lock:
                    s.bridge_seqs.append(h.seq)
                    s.seq_topics[h.seq].append(topic.name)

        return handler

    def on_command(_k: str, p: bytes) -> None:
        m = decode(p, BodyCommand)
        if m.header.source == "modes" and not m.stop:
            with s.lock:
                s.active_commands += 1

    bus = r.robot_bus
    bus.subscribe_raw(keys.HEALTH.pattern(ROBOT), on_health)
    bus.subscribe_raw(keys.JOINT_TARGETS.pattern(ROBOT), on_targets)
    bus.subscribe_raw(keys.HAND_POSE.pattern(ROBOT), on_pose)
    bus.subscribe_raw(keys.BODY_COMMAND.pattern(ROBOT), on_command)
    for topic in (*BRIDGE_KEYS, keys.HEALTH):
        pattern = topic.key(ROBOT, service="servo_bridge") if topic.params else topic.pattern(ROBOT)
        bus.subscribe_raw(pattern, on_bridge(topic))


def estop_cycle(s: Soak, r, n: int) -> None:  # type: ignore[no-untyped-def]
    """Send one e-stop from the operator side; it must latch; then reset it."""
    bus = r.operator_bus
    t0 = time.time_ns()
    bus.publish(keys.ESTOP, EStop(header=Header.make("soak", n), reason=f"soak {n}"))
    s.estops_sent += 1

    def latched() -> bool:
        return any(
            m.estopped and m.header.stamp_ns >= t0 for _, m in r.safety.since(keys.SAFETY_STATE, t0)
        )

    if wait_for(latched, timeout_s=2.0, period_s=0.01):
        s.estops_latched += 1
        first = next(m for _, m in r.safety.since(keys.SAFETY_STATE, t0) if m.estopped)
        s.latch_ms.append((first.header.stamp_ns - t0) / 1e6)
    time.sleep(1.0)
    t1 = time.time_ns()
    last = r.safety.last(keys.SAFETY_STATE)
    latch = last[1].latch_id if last is not None else ""
    reset = EStopReset(header=Header.make("soak", n), confirm=True, reason="soak", latch_id=latch)
    bus.publish(keys.ESTOP_RESET, reset)

    def cleared() -> bool:
        rows: list[tuple[int, SafetyState]] = r.safety.since(keys.SAFETY_STATE, t1)
        return any(not m.estopped for _, m in rows)

    if wait_for(cleared, timeout_s=3.0, period_s=0.02):
        s.resets_cleared += 1


def minute_stats(series: list[tuple[float, float]], start: float, end: float) -> float | None:
    vals = [v for t, v in series if start <= t < end]
    return float(np.median(vals)) if vals else None


def report(s: Soak) -> dict[str, object]:
    window = min(60.0, s.duration_s / 4)
    end = s.duration_s
    out: dict[str, object] = {"duration_s": round(s.t(), 1), "window_s": window}
    rss = {}
    for name, series in sorted(s.rss_mb.items()):
        first = minute_stats(series, window, 2 * window)  # skip start-up (lazy imports, caches)
        last = minute_stats(series, end - window, end + 60)
        ts = np.array([t for t, _ in series if t >= window])
        vs = np.array([v for t, v in series if t >= window])
        slope = float(np.polyfit(ts / 60.0, vs, 1)[0]) if len(ts) > 10 else None
        rss[name] = {
            "first_mb": None if first is None else round(first, 1),
            "last_mb": None if last is None else round(last, 1),
            "slope_mb_per_min": None if slope is None else round(slope, 3),
        }
    out["rss"] = rss
    lat_first = minute_stats(s.latency_ms, window, 2 * window)
    lat_last = minute_stats(s.latency_ms, end - window, end + 60)
    lat = np.array([v for _, v in s.latency_ms]) if s.latency_ms else np.zeros(1)
    pose = np.array([v for _, v in s.pose_latency_ms]) if s.pose_latency_ms else np.zeros(1)
    out["pose_latency_ms"] = {
        "first_window_median": minute_stats(s.pose_latency_ms, window, 2 * window),
        "last_window_median": minute_stats(s.pose_latency_ms, end - window, end + 60),
        "p50": round(float(np.percentile(pose, 50)), 1),
        "samples": len(s.pose_latency_ms),
    }
    out["e2e_latency_ms"] = {
        "first_window_median": None if lat_first is None else round(lat_first, 1),
        "last_window_median": None if lat_last is None else round(lat_last, 1),
        "p50": round(float(np.percentile(lat, 50)), 1),
        "p99": round(float(np.percentile(lat, 99)), 1),
        "samples": len(s.latency_ms),
    }
    seqs = np.array(sorted(set(s.bridge_seqs)))
    gaps = int(np.sum(np.diff(seqs) - 1)) if len(seqs) > 1 else 0
    out["bridge_messages"] = {
        "received": len(s.bridge_seqs),
        "missing_seq": gaps,
        "duplicates": len(s.bridge_seqs) - len(seqs),
    }
    out["estop"] = {
        "sent": s.estops_sent,
        "latched": s.estops_latched,
        "reset_cleared": s.resets_cleared,
        "latch_ms_max": round(max(s.latch_ms), 1) if s.latch_ms else None,
        "latch_ms_median": round(float(np.median(s.latch_ms)), 1) if s.latch_ms else None,
    }
    out["health"] = {
        n: {
            "tick_hz": round(h.tick_hz, 1),
            "malformed": h.malformed,
            "late_p99_ms": round(h.late_p99_ms, 1),
            "published": h.published,
        }
        for n, h in sorted(s.health.items())
    }
    out["modes_active_commands"] = s.active_commands
    return out


def run(
    duration_s: float = 600.0, estop_period_s: float = 20.0, log: Path | None = None
) -> dict[str, object]:
    # As the pipeline fault tests (conftest.PIPELINE_ENV): a soak measures leaks, losses and
    # backlog, not a slow machine, so modes' rate and latency interlock is relaxed.
    env = {
        "HYPERPALM_SERVO_BRIDGE_DRIVER": "sim",
        "HYPERPALM_CAMERA_DRIVER": "demo",
        "HYPERPALM_MODES_MIN_INPUT_HZ": "4",
        "HYPERPALM_MODES_MAX_LATENCY_MS": "600",
    }
    log = log or Path(tempfile.mkdtemp(prefix="hp-soak-")) / "soak.log"
    with rig(SERVICES, env, log) as r:
        assert wait_for(lambda: all(r.health_from(n, 0) for n in SERVICES), timeout_s=120), (
            f"services not up; dead {r.dead()}"
        )
        s = Soak(duration_s)
        watch(s, r)
        n = 0
        next_estop = estop_period_s
        while s.t() < duration_s:
            if s.t() >= next_estop:
                n += 1
                estop_cycle(s, r, n)
                next_estop += estop_period_s
            time.sleep(0.2)
            r.robot.trim(10.0)
            r.operator.trim(10.0)
            r.safety.trim(10.0)
        dead = r.dead()
        result = report(s)
        result["dead"] = dead
        return result


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--duration", type=float, default=600.0)
    p.add_argument("--estop-period", type=float, default=20.0)
    p.add_argument("--json", type=Path, default=None)
    args = p.parse_args()
    result = run(args.duration, args.estop_period)
    text = json.dumps(result, indent=2)
    print(text)
    if args.json:
        args.json.write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
