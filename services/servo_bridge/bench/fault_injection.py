"""Fault injection: kill the gait process while the robot walks; time the bridge's hold and sit.

Runs a Zenoh router in this process, then ``python -m hyperpalm_servo_bridge`` and
``python -m hyperpalm_gait`` as separate processes, walks the robot with BODY_COMMANDs,
SIGKILLs the gait, and reads the bridge's SAFETY_STATE / JOINT_STATES to measure, from the
last joint target seen on the bus: when the hold began, when sitting began, and when torque
went off. ``--driver dry-run --scripted`` replaces gait and sim by a scripted target
publisher in a subprocess (for machines without MuJoCo).

    python services/servo_bridge/bench/fault_injection.py [--driver sim|dry-run] [--scripted]
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import asdict, dataclass

import numpy as np

from hyperpalm_runtime.testing import loopback_router, peer_env, peer_settings, wait_for
from hyperpalm_runtime.zenoh_bus import ZenohBus
from hyperpalm_schemas import JOINT_NAMES, BodyCommand, Header, SafetyLayer, SafetyState, keys

SCRIPTED = """
import math, sys, time
from hyperpalm_runtime.settings import RuntimeSettings
from hyperpalm_runtime.zenoh_bus import ZenohBus
from hyperpalm_schemas import Header, JointTargets, keys
from hyperpalm_servo_bridge.limits import stand_pose
bus, q0, seq = ZenohBus(RuntimeSettings()), stand_pose(), 0
while True:
    seq += 1
    q = q0.copy()
    q[1::3] += 0.15 * math.sin(2 * math.pi * time.time() / 0.36)
    msg = JointTargets(header=Header.make("scripted", seq), positions_rad=list(q),
                       commander="scripted-gait")
    bus.publish(keys.JOINT_TARGETS, msg)
    time.sleep(0.01)
"""


@dataclass
class Result:
    driver: str
    hold_pose: str
    commander: str
    walked_m: float
    hold_after_ms: float
    sit_after_ms: float
    torque_off_after_ms: float
    kill_to_last_target_ms: float
    hold_setting_ms: float
    sit_setting_ms: float
    hold_drift_rad: float
    """Largest change of any measured joint while holding."""
    sit_max_speed_rps: float
    """Fastest measured joint while sitting down, over 100 ms windows."""
    sit_fastest: str
    fell: bool
    max_tilt_deg: float
    """Largest roll or pitch after the kill, and when (from the last target)."""
    max_tilt_after_ms: float
    body_height_min_m: float | None
    body_height_end_m: float | None


def run(
    driver: str = "sim", scripted: bool = False, walk_s: float = 4.0, hold_pose: str = "last"
) -> Result:
    hold_ms, sit_ms = 100.0, 1000.0
    with loopback_router() as endpoint:
        env = peer_env(endpoint) | {
            "HYPERPALM_SERVO_BRIDGE_DRIVER": driver,
            "HYPERPALM_SERVO_BRIDGE_WATCHDOG_HOLD_MS": str(hold_ms),
            "HYPERPALM_SERVO_BRIDGE_WATCHDOG_SIT_MS": str(sit_ms),
            "HYPERPALM_SERVO_BRIDGE_CAMERA_HZ": "0",
            "HYPERPALM_SERVO_BRIDGE_WATCHDOG_HOLD_POSE": hold_pose,
            "HYPERPALM_LOG_LEVEL": "WARNING",
        }
        bus = ZenohBus(peer_settings(endpoint))
        safety = bus.events(keys.SAFETY_STATE, maxlen=10_000, wake=False)
        joints = bus.events(keys.JOINT_STATES, maxlen=100_000, wake=False)
        targets = bus.events(keys.JOINT_TARGETS, maxlen=100_000, wake=False)
        body = bus.events(keys.BODY_STATE, maxlen=100_000, wake=False)
        procs: list[subprocess.Popen[bytes]] = []
        try:
            bridge = subprocess.Popen([sys.executable, "-m", "hyperpalm_servo_bridge"], env=env)
            procs.append(bridge)
            argv = ["-c", SCRIPTED] if scripted else ["-m", "hyperpalm_gait"]
            gait = subprocess.Popen([sys.executable, *argv], env=env)
            procs.append(gait)
            seq = 0

            def walk(stop: bool = False) -> None:
                nonlocal seq
                seq += 1
                vx = 0.0 if stop else 0.15
                cmd = BodyCommand(
                    header=Header.make("fault", seq), ttl_ms=300, vx_mps=vx, stop=stop
                )
                bus.publish(keys.BODY_COMMAND, cmd)

            states: list[SafetyState] = []

            def following() -> bool:
                walk(stop=True)  # as modes does until the robot is ready: the gait arms on it
                states.extend(safety.drain())
                moving = (SafetyLayer.NONE, SafetyLayer.RATE_LIMIT, SafetyLayer.CLAMP)
                return any(s.layer in moving and s.torque_enabled for s in states[-3:])

            if not wait_for(following, timeout_s=60.0, period_s=0.05):
                raise RuntimeError(f"bridge never followed the gait; last states {states[-3:]}")
            for _ in range(6):  # the operator's fresh intent once the robot is ready
                walk(stop=True)
                time.sleep(0.05)
            start = (body.drain() or [None])[-1]
            t_end = time.monotonic() + walk_s
            while time.monotonic() < t_end:
                walk()
                time.sleep(0.05)
            walked = (body.drain() or [None])[-1]
            commander = states[-1].lease_holder
            safety.drain()
            kill_ns = time.time_ns()
            gait.send_signal(signal.SIGKILL)
            gait.wait()
            seen: list[SafetyState] = []

            def torque_off() -> bool:
                seen.extend(safety.drain())
                return any(s.layer == SafetyLayer.TORQUE_OFF for s in seen)

            if not wait_for(torque_off, timeout_s=20.0):
                raise RuntimeError(f"no torque off after the kill; saw {[s.layer for s in seen]}")
            time.sleep(0.3)
            last_target = max(t.header.stamp_ns for t in targets.drain())
            first: dict[SafetyLayer, int] = {}
            for s in seen:
                first.setdefault(s.layer, s.header.stamp_ns)
            after = body.drain()
            js = joints.drain()
            assert not js[-1].torque_enabled
        finally:
            for p in reversed(procs):
                if p.poll() is None:
                    p.send_signal(signal.SIGTERM)
            for p in procs:
                try:
                    p.wait(10)
                except subprocess.TimeoutExpired:
                    p.kill()
            bus.close()

    def ms(layer: SafetyLayer) -> float:
        return (first[layer] - last_target) / 1e6

    def window(a: SafetyLayer, b: SafetyLayer) -> tuple[np.ndarray, np.ndarray]:
        rows = [j for j in js if first[a] <= j.header.stamp_ns < first[b]]
        t = np.array([j.header.stamp_ns / 1e9 for j in rows])
        return t, np.array([j.positions_rad for j in rows])

    _, held = window(SafetyLayer.WATCHDOG_HOLD, SafetyLayer.WATCHDOG_SIT)
    t_sit, sitting = window(SafetyLayer.WATCHDOG_SIT, SafetyLayer.TORQUE_OFF)
    # Speed over 100 ms windows: a single late JointStates stamp must not read as a spike.
    later = np.searchsorted(t_sit, t_sit + 0.1)
    ok = later < len(t_sit)
    span = t_sit[later[ok]] - t_sit[ok]
    smooth = np.abs(sitting[later[ok]] - sitting[ok]) / span[:, None]
    t_sit = t_sit[ok]

    def fastest(v: np.ndarray, t: np.ndarray) -> str:
        if not len(v):
            return ""
        i, j = np.unravel_index(int(np.argmax(v)), v.shape)
        return f"{JOINT_NAMES[j]} at +{(t[i] - t[0]) * 1e3:.0f} ms into the sit"

    tilts = [max(abs(b.euler_deg[0]), abs(b.euler_deg[1])) for b in after]
    dist = 0.0
    if start is not None and walked is not None:
        dist = walked.position_m[0] - start.position_m[0]
    return Result(
        driver=driver,
        hold_pose=hold_pose,
        commander=commander,
        walked_m=round(dist, 3),
        hold_after_ms=round(ms(SafetyLayer.WATCHDOG_HOLD), 1),
        sit_after_ms=round(ms(SafetyLayer.WATCHDOG_SIT), 1),
        torque_off_after_ms=round(ms(SafetyLayer.TORQUE_OFF), 1),
        kill_to_last_target_ms=round((last_target - kill_ns) / 1e6, 1),
        hold_setting_ms=hold_ms,
        sit_setting_ms=sit_ms,
        hold_drift_rad=round(float(np.max(np.abs(held - held[0]))), 4) if len(held) else 0.0,
        sit_max_speed_rps=round(float(np.max(smooth)), 3) if len(smooth) else 0.0,
        sit_fastest=fastest(smooth, t_sit),
        fell=any(b.fallen for b in after),
        max_tilt_deg=round(max(tilts), 1) if tilts else 0.0,
        max_tilt_after_ms=round((after[int(np.argmax(tilts))].header.stamp_ns - last_target) / 1e6)
        if tilts
        else 0.0,
        body_height_min_m=round(min(b.position_m[2] for b in after), 3) if after else None,
        body_height_end_m=round(after[-1].position_m[2], 3) if after else None,
    )


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--driver", default="sim")
    p.add_argument("--scripted", action="store_true", help="scripted targets instead of the gait")
    p.add_argument("--walk-s", type=float, default=4.0)
    p.add_argument("--runs", type=int, default=1)
    p.add_argument("--hold-pose", default="last", choices=["last", "stand"])
    args = p.parse_args()
    os.environ.setdefault("MUJOCO_GL", "egl")
    for _ in range(args.runs):
        print(json.dumps(asdict(run(args.driver, args.scripted, args.walk_s, args.hold_pose))))


if __name__ == "__main__":
    main()
