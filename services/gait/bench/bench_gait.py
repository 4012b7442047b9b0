"""Gait figures in the MuJoCo simulation, and the 100 Hz loop's jitter with the real runner.

Run: MUJOCO_GL=egl .venv/bin/python services/gait/bench/bench_gait.py [--jitter-s 5]
"""

from __future__ import annotations

import argparse
import os
import threading
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np

from hyperpalm_gait.service import GaitService
from hyperpalm_gait.settings import GaitSettings
from hyperpalm_gait.simloop import SimLoop, track_poses
from hyperpalm_runtime.bus import MemoryBus
from hyperpalm_runtime.service import Service, ServiceRunner
from hyperpalm_schemas import BodyCommand, Header, keys


def walk(seconds: float, ramp_s: float = 2.0, **command: float) -> dict[str, float]:
    loop = SimLoop()
    loop.run(1.0)
    start = time.perf_counter()
    loop.run(seconds, **command)
    wall = time.perf_counter() - start
    t, p, r = loop.trace.arrays()
    on = t > 1.0
    t, p, r = t[on], p[on], r[on]
    s = t >= t[0] + ramp_s
    span = t[s][-1] - t[s][0]
    yaw = np.unwrap(r[s][:, 2])
    return {
        "speed_mps": float((p[s][-1, 0] - p[s][0, 0]) / span),
        "speed_all_mps": float(np.linalg.norm(p[-1, :2] - p[0, :2]) / (t[-1] - t[0])),
        "lateral_drift_m": float(p[-1, 1] - p[0, 1]),
        "yaw_rate_rps": float((yaw[-1] - yaw[0]) / span),
        "max_roll_deg": float(np.degrees(np.abs(r[:, 0]).max())),
        "max_pitch_deg": float(np.degrees(np.abs(r[:, 1]).max())),
        "min_height_m": float(p[:, 2].min()),
        "fallen": float(loop.fallen()),
        "realtime_factor": seconds / wall,
    }


class Idle(Service):
    """Baseline: the same runner and rate, a tick that does nothing."""

    name = "idle"
    rate_hz = 100.0

    def tick(self, now_ns: int) -> None:
        pass


def jitter(service: Service, seconds: float, feed: bool) -> dict[str, float]:
    """Run ``service`` under the real ServiceRunner for ``seconds``; lateness percentiles."""
    runner = ServiceRunner(service, health_period_s=1.0)
    thread = threading.Thread(target=runner.run, daemon=True)
    tick_s: list[float] = []
    inner = service.tick

    def timed(now_ns: int) -> None:
        t0 = time.thread_time()  # CPU time: what the tick costs, not how long it waited
        inner(now_ns)
        tick_s.append(time.thread_time() - t0)

    service.tick = timed
    thread.start()
    end = time.monotonic() + seconds
    seq = 0
    while time.monotonic() < end:
        if feed:  # the modes service sends commands at about camera rate
            seq += 1
            header = Header(source="bench", seq=seq, stamp_ns=time.time_ns())
            cmd = BodyCommand(header=header, ttl_ms=200, vx_mps=0.15, pitch_rad=0.05)
            service.bus.publish(keys.BODY_COMMAND, cmd)
        if isinstance(service.bus, MemoryBus):
            service.bus.sent.clear()
        time.sleep(1 / 30)
    runner.stop()
    thread.join(5.0)
    late = np.asarray(service.stats.lateness_s) * 1e3
    return {
        "ticks": float(service.stats.ticks),
        "rate_hz": service.stats.ticks / seconds,
        "p50_ms": float(np.percentile(late, 50)),
        "p99_ms": float(np.percentile(late, 99)),
        "max_ms": float(late.max()),
        "tick_mean_ms": float(np.mean(tick_s) * 1e3),
        "tick_p99_ms": float(np.percentile(tick_s, 99) * 1e3),
    }


def camera_cost(frames: int = 20) -> dict[str, float]:
    """CPU cost of the sim's front camera (headless GL) and of the JPEG encoding."""
    from hyperpalm_robot.sim import Camera, RobotSim, encode_jpeg

    sim = RobotSim()
    camera = Camera(sim.model)
    rgb = camera.render(sim.data.qpos)  # the first render builds the GL context
    t0 = time.process_time()
    for _ in range(frames):
        rgb = camera.render(sim.data.qpos)
    t1 = time.process_time()
    for _ in range(frames):
        jpeg = encode_jpeg(rgb)
    t2 = time.process_time()
    camera.close()
    return {
        "render_ms": (t1 - t0) / frames * 1e3,
        "jpeg_ms": (t2 - t1) / frames * 1e3,
        "jpeg_kb": len(jpeg) / 1e3,
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--jitter-s", type=float, default=5.0)
    ap.add_argument("--walk-s", type=float, default=10.0)
    args = ap.parse_args()

    print(f"== walk forward, commanded 0.15 m/s for {args.walk_s:.0f} s (sim time)")
    fwd = walk(args.walk_s, vx_mps=0.15)
    print(
        f"  speed {fwd['speed_mps']:.3f} m/s steady (after 2 s ramp), "
        f"{fwd['speed_all_mps']:.3f} m/s incl. ramp; error {abs(fwd['speed_mps'] / 0.15 - 1):.1%}"
    )
    print(
        f"  lateral drift {fwd['lateral_drift_m'] * 100:.1f} cm, max |roll| "
        f"{fwd['max_roll_deg']:.2f} deg, max |pitch| {fwd['max_pitch_deg']:.2f} deg, "
        f"min height {fwd['min_height_m']:.3f} m, fallen={bool(fwd['fallen'])}, "
        f"{fwd['realtime_factor']:.1f}x real time"
    )

    print(f"== turn in place, commanded 0.5 rad/s for {args.walk_s:.0f} s")
    turn = walk(args.walk_s, yaw_rate_rps=0.5)
    print(
        f"  yaw rate {turn['yaw_rate_rps']:.3f} rad/s; "
        f"error {abs(turn['yaw_rate_rps'] / 0.5 - 1):.1%}, "
        f"drift {turn['speed_all_mps'] * args.walk_s * 100:.1f} cm, max |roll| "
        f"{turn['max_roll_deg']:.2f} deg, max |pitch| {turn['max_pitch_deg']:.2f} deg, "
        f"fallen={bool(turn['fallen'])}"
    )

    print("== body-pose tracking (steady state, 0.5 s mean after 1 s settle)")
    print(f"  {'command':<12} {'commanded':>40} {'measured':>40} {'err mm':>7} {'err deg':>7}")
    scale = np.array([1e3, 1e3, 1e3, 57.2958, 57.2958, 57.2958])
    for row in track_poses(SimLoop()):
        c = " ".join(f"{v:6.1f}" for v in row.commanded * scale)
        m = " ".join(f"{v:6.1f}" for v in row.measured * scale)
        print(f"  {row.name:<12} {c:>40} {m:>40} {row.translation_mm:7.1f} {row.rotation_deg:7.2f}")
    print("  (x y z in mm, roll pitch yaw in deg)")

    cam = camera_cost()
    print(
        f"== front camera {os.environ['MUJOCO_GL']}: render {cam['render_ms']:.1f} ms CPU, "
        f"JPEG {cam['jpeg_ms']:.1f} ms CPU, {cam['jpeg_kb']:.1f} kB per frame"
    )

    print(f"== 100 Hz loop jitter, real ServiceRunner, {args.jitter_s:.0f} s each")
    base = jitter(Idle(MemoryBus()), args.jitter_s, feed=False)
    gait = jitter(GaitService(MemoryBus(), GaitSettings(commander="bench")), args.jitter_s, True)
    for name, r in (("idle baseline", base), ("gait walking", gait)):
        print(
            f"  {name:<14} rate {r['rate_hz']:.1f} Hz, lateness p50 {r['p50_ms']:.3f} ms, "
            f"p99 {r['p99_ms']:.3f} ms, max {r['max_ms']:.2f} ms; "
            f"tick CPU {r['tick_mean_ms']:.3f} ms mean, {r['tick_p99_ms']:.3f} ms p99"
        )
    print(f"  gait/idle p99 lateness ratio {gait['p99_ms'] / max(base['p99_ms'], 1e-6):.2f}")
    print(f"  machine load average (1 min) {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
