"""Drive the running gait + servo_bridge(sim) over Zenoh and print what the simulated body did.

Start the robot side first, then run this:
    HYPERPALM_SERVO_BRIDGE_DRIVER=sim MUJOCO_GL=egl hyperpalm up gait servo_bridge --duration 60
    .venv/bin/python services/gait/bench/live_zenoh.py
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from hyperpalm_runtime.settings import RuntimeSettings
from hyperpalm_runtime.zenoh_bus import ZenohBus
from hyperpalm_schemas import BodyCommand, BodyState, Header, keys


def main() -> None:
    bus = ZenohBus(RuntimeSettings())
    body = bus.latest(keys.BODY_STATE, wake=False)
    cam = bus.latest(keys.ROBOT_CAMERA, wake=False)
    safety = bus.latest(keys.SAFETY_STATE, wake=False)
    seq = 0

    def now_body() -> BodyState:
        b = body.peek()
        if b is None:
            raise SystemExit("no body state: is the servo bridge running with the sim driver?")
        return b

    def show(label: str) -> None:
        b = now_body()
        print(f"{label:<28} position {np.round(b.position_m, 3)} m, rpy {np.round(b.euler_deg, 1)}")

    def send(seconds: float, **fields: Any) -> None:
        nonlocal seq
        end = time.monotonic() + seconds
        while time.monotonic() < end:  # as the modes service does: ~30 Hz, short TTL
            seq += 1
            header = Header(source="live", seq=seq, stamp_ns=time.time_ns())
            bus.publish(keys.BODY_COMMAND, BodyCommand(header=header, ttl_ms=200, **fields))
            time.sleep(1 / 30)

    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and body.peek() is None:
        time.sleep(0.1)
    time.sleep(3.0)  # the bridge's start-up ramp
    show("standing")
    p0, t0 = np.array(now_body().position_m), time.monotonic()
    send(6.0, vx_mps=0.15)
    moved = np.array(now_body().position_m) - p0
    print(f"walked {np.round(moved, 3)} m in {time.monotonic() - t0:.2f} s (0.15 m/s commanded)")
    time.sleep(2.0)
    show("2 s after the TTL ran out")
    send(2.0, stop=True, pitch_rad=0.2)
    show("pitch 0.2 rad (11.5 deg)")
    send(2.0, stop=True, z_m=-0.04)
    show("z -0.04 m")
    frame = cam.peek()
    print("robot camera frames", cam.received, frame and (frame.width, frame.height))
    state = safety.peek()
    print("safety", state and (state.layer.value, state.lease_holder))
    bus.close()


if __name__ == "__main__":
    main()
