"""CPU cost of one tick of each service, in process, on a MemoryBus: no Zenoh, no pipeline.

    python bench/tick_cost.py [--services gait,servo_bridge] [--ticks 2000]
    python bench/tick_cost.py --profile gait [--ticks 3000] [--sort tottime]

Each rig drives a real service the way the pipeline does: its inputs arrive as encoded payloads
(their decoding is the service's cost, as in its Zenoh callbacks), then ``tick`` runs and its
outputs are encoded. A tick's cost is the process CPU time (``time.process_time_ns``) of
delivering that tick's inputs plus the tick. ``--profile`` runs one rig under cProfile instead.

It imports only the services' packages (no tools): ``tick_ab.py`` runs it
as a script against another checkout (a baseline) through PYTHONPATH.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import math
import os
import pstats
import time
from collections.abc import Callable
from typing import Any

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")

TICK_NS = 10_000_000
T0_NS = 1_000_000_000_000

Rig = Callable[[int], None]
"""One tick of a rig: deliver tick ``i``'s inputs and run the service's tick."""


def _deliver(bus: Any, payloads: list[tuple[str, bytes]]) -> None:
    for key, payload in payloads:
        bus.put_raw(key, payload)


def _rig_bus() -> Any:
    """A MemoryBus whose key matching is cached and which keeps nothing it sends: Zenoh
    matches keys in Rust, so the in-memory bus's Python matching would only blur the figures.
    Stamps are not checked against the wall clock, as the rigs run faster than real time."""
    from hyperpalm_runtime.bus import MemoryBus, RawHandler, key_matches

    class RigBus(MemoryBus):
        def __init__(self) -> None:
            super().__init__(max_future_ms=0)
            self._rig_subs: list[tuple[str, RawHandler]] = []
            self._routes: dict[str, list[RawHandler]] = {}

        def subscribe_raw(self, pattern: str, handler: RawHandler) -> None:
            self._rig_subs.append((pattern, handler))
            self._routes.clear()

        def put_raw(self, key: str, payload: bytes) -> None:
            route = self._routes.get(key)
            if route is None:
                route = [h for p, h in self._rig_subs if key_matches(p, key)]
                self._routes[key] = route
            for handler in route:
                handler(key, payload)

    return RigBus()


def gait_rig() -> tuple[Rig, Callable[[], str]]:
    """The gait at 100 Hz, armed and walking: a new command every 3rd tick (camera rate), the
    bridge's joint and body states every tick, as in the demo."""
    from hyperpalm_gait.service import GaitService
    from hyperpalm_gait.settings import GaitSettings
    from hyperpalm_robot.kinematics import standing_angles
    from hyperpalm_schemas import (
        BodyCommand,
        BodyState,
        Header,
        JointStates,
        SafetyLayer,
        SafetyState,
        encode,
        keys,
    )

    bus = _rig_bus()
    svc = GaitService(bus, GaitSettings())
    q = standing_angles()

    def bridge_states(i: int) -> list[tuple[str, bytes]]:
        stamp = T0_NS + i * TICK_NS
        header = Header(source="servo_bridge", seq=2 * i + 10, stamp_ns=stamp)
        wobble = 0.02 * math.sin(i / 7)
        joints = JointStates(
            header=header,
            positions_rad=[float(v) + wobble for v in q],
            velocities_rps=[0.1 * wobble] * 12,
            efforts_nm=[0.3] * 12,
            torque_enabled=True,
        )
        body = BodyState(
            header=header.model_copy(update={"seq": 2 * i + 11}),
            position_m=(0.01 * i / 100, 0.0, 0.2),
            quaternion_wxyz=(1.0, 0.0, 0.0, 0.0),
            euler_deg=(2.0 * wobble, 3.0 * wobble, 0.0),
            velocity_mps=(0.12, 0.01, 0.0),
        )
        return [
            (keys.JOINT_STATES.key(bus.robot), encode(joints)),
            (keys.BODY_STATE.key(bus.robot), encode(body)),
        ]

    def command(i: int, stop: bool = False) -> tuple[str, bytes]:
        stamp = T0_NS + i * TICK_NS
        header = Header(source="modes", seq=i + 10, stamp_ns=stamp, origin_stamp_ns=stamp - 1)
        turn = 0.4 * math.sin(i / 300)
        cmd = BodyCommand(
            header=header, ttl_ms=200, stop=stop, vx_mps=0.0 if stop else 0.15,
            vy_mps=0.0 if stop else 0.03, yaw_rate_rps=0.0 if stop else turn, pitch_rad=0.05,
            z_m=0.01,
        )  # fmt: skip
        return keys.BODY_COMMAND.key(bus.robot), encode(cmd)

    safety = SafetyState(
        header=Header(source="servo_bridge", seq=1, stamp_ns=T0_NS - 2 * TICK_NS),
        estopped=False,
        torque_enabled=True,
        layer=SafetyLayer.NONE,
        lease_holder=svc.commander,
    )
    _deliver(bus, [*bridge_states(-2), (keys.SAFETY_STATE.key(bus.robot), encode(safety))])
    _deliver(bus, [command(-1, stop=True)])
    svc.tick(T0_NS - TICK_NS)
    inputs: dict[int, list[tuple[str, bytes]]] = {}

    def prepare(i: int) -> None:
        inputs[i] = bridge_states(i) + ([command(i)] if i % 3 == 0 else [])

    def tick(i: int) -> None:
        _deliver(bus, inputs.pop(i))
        svc.tick(T0_NS + i * TICK_NS)

    def check() -> str:
        return f"armed={svc.armed} walking={svc.controller.walking} sent={bus.published}"

    return _prepared(prepare, tick, bus), check


def _prepared(prepare: Callable[[int], None], tick: Rig, bus: Any) -> Rig:
    """A rig whose inputs for tick i are built (and encoded) before the timed part."""

    def run(i: int) -> None:
        if i < 0:  # the harness's signal to build inputs outside the timed region
            prepare(-i - 1)
            return
        tick(i)

    return run


def servo_bridge_rig(driver_name: str) -> tuple[Rig, Callable[[], str]]:
    """The bridge at 100 Hz following a gait: a new target every tick, the driver ``sim``
    (MuJoCo stepped 10 ms per tick, no camera) or ``dry-run`` (what a servo bus costs Python)."""
    from hyperpalm_schemas import Header, JointTargets, encode, keys
    from hyperpalm_servo_bridge.drivers.base import ServoDriver
    from hyperpalm_servo_bridge.drivers.dry_run import DryRunDriver
    from hyperpalm_servo_bridge.limits import stand_pose
    from hyperpalm_servo_bridge.service import ServoBridgeService
    from hyperpalm_servo_bridge.settings import ServoBridgeSettings

    clock = [T0_NS / 1e9]
    driver: ServoDriver
    if driver_name == "sim":
        from hyperpalm_servo_bridge.drivers.sim import SimDriver

        driver = SimDriver(realtime=True, camera_max_fps=0.0, clock=lambda: clock[0])
    else:
        driver = DryRunDriver(stand_pose())
    bus = _rig_bus()
    svc = ServoBridgeService(bus, ServoBridgeSettings(camera_hz=0.0), driver=driver)
    stand = stand_pose()
    inputs: dict[int, list[tuple[str, bytes]]] = {}

    def prepare(i: int) -> None:
        stamp = T0_NS + i * TICK_NS
        header = Header(source="gait", seq=i + 1, stamp_ns=stamp, origin_stamp_ns=stamp - 5)
        q = stand + 0.03 * np.sin(i / 20 + np.arange(12))
        msg = JointTargets(header=header, positions_rad=[float(v) for v in q], commander="gait")
        inputs[i] = [(keys.JOINT_TARGETS.key(bus.robot), encode(msg))]

    def tick(i: int) -> None:
        clock[0] = (T0_NS + i * TICK_NS) / 1e9
        _deliver(bus, inputs.pop(i))
        svc.tick(T0_NS + i * TICK_NS)

    def check() -> str:
        layer, _ = svc.chain.layer(clock[0])
        return f"torque={svc.torque_on} layer={layer.value} holder={svc.chain.lease_holder}"

    return _prepared(prepare, tick, bus), check


def camera_rig() -> tuple[Rig, Callable[[], str]]:
    """The camera on the demo source at 640x480: render a frame, publish colour and depth."""
    from hyperpalm_camera.service import CameraService
    from hyperpalm_camera.settings import CameraSettings

    bus = _rig_bus()
    svc = CameraService(bus, CameraSettings(driver="demo"), threaded=False)
    period_ns = int(1e9 / svc.settings.fps)

    def tick(i: int) -> None:
        svc.tick(T0_NS + i * period_ns)

    def check() -> str:
        return f"frames={svc.source.captured} published={bus.published}"

    return _prepared(lambda i: None, tick, bus), check


def pose_rig() -> tuple[Rig, Callable[[], str]]:
    """Pose (robust, with depth) per camera frame: the frame's depth, then its landmarks,
    from a simulated hand moving in front of a D435."""
    from hyperpalm_pose.geometry import R_REF
    from hyperpalm_pose.service import PoseService
    from hyperpalm_pose.settings import PoseSettings
    from hyperpalm_pose.sim.posed import PosedHand
    from hyperpalm_pose.sim.render import D435
    from hyperpalm_schemas import CameraInfo, DepthFrame, HandLandmarks, Header, encode, keys
    from hyperpalm_schemas.rotations import axis_rotation

    bus = _rig_bus()
    svc = PoseService(bus, PoseSettings())
    k = D435
    info = CameraInfo(
        header=Header(source="camera", seq=1, stamp_ns=T0_NS), camera="color", driver="sim",
        width=k.width, height=k.height, fx=k.fx, fy=k.fy, cx=k.cx, cy=k.cy, has_depth=True,
        depth_scale_m=0.001, fps=30.0,
    )  # fmt: skip
    bus.put_raw(keys.CAMERA_INFO.key(bus.robot), encode(info))
    hands = []
    for j in range(8):  # a hand drifting and turning: the filters see motion
        rot = axis_rotation(0, np.radians(10 + 3 * j)) @ axis_rotation(1, np.radians(2 * j))
        hands.append(PosedHand(rot @ R_REF, np.array([0.01 * j, -0.005 * j, 0.5 + 0.01 * j])))
    depths = [np.round(h.depth / 0.001).astype(np.uint16) for h in hands]
    inputs: dict[int, list[tuple[str, bytes]]] = {}
    period_ns = 33_333_333

    def prepare(i: int) -> None:
        seq, hand = i + 1, hands[(i // 4) % len(hands)]
        stamp = T0_NS + i * period_ns
        depth = DepthFrame(
            header=Header(source="camera", seq=2 * seq, stamp_ns=stamp, origin_stamp_ns=stamp),
            camera="color", frame_seq=seq, width=k.width, height=k.height, depth_scale_m=0.001,
            depth=depths[(i // 4) % len(hands)],
        )  # fmt: skip
        lm = HandLandmarks(
            header=Header(source="gesture", seq=seq, stamp_ns=stamp + 1, origin_stamp_ns=stamp),
            frame_seq=seq, image_width=k.width, image_height=k.height, detected=True,
            points_px=[(float(u), float(v), 0.0) for u, v in hand.uv],
            world_m=[(float(a), float(b), float(c)) for a, b, c in hand.world], score=0.9,
        )  # fmt: skip
        inputs[i] = [
            (keys.DEPTH.key(bus.robot, camera="color"), encode(depth)),
            (keys.LANDMARKS.key(bus.robot), encode(lm)),
        ]

    def tick(i: int) -> None:
        _deliver(bus, inputs.pop(i))
        svc.tick(T0_NS + i * period_ns + 2)

    def check() -> str:
        return f"poses={bus.published} method={svc.settings.method}"

    return _prepared(prepare, tick, bus), check


RIGS: dict[str, Callable[[], tuple[Rig, Callable[[], str]]]] = {
    "gait": gait_rig,
    "servo_bridge": lambda: servo_bridge_rig("sim"),
    "servo_bridge_dry": lambda: servo_bridge_rig("dry-run"),
    "camera": camera_rig,
    "pose": pose_rig,
}
RATE_HZ = {"gait": 100.0, "servo_bridge": 100.0, "servo_bridge_dry": 100.0}
"""Ticks a second: the 100 Hz loops; the others tick once per camera frame (30 Hz)."""
CAMERA_HZ = 30.0


def measure(name: str, ticks: int, warmup: int = 200) -> dict[str, Any]:
    """Per-tick process CPU time (µs) of ``ticks`` ticks of one rig, after a warm-up."""
    rig, check = RIGS[name]()
    costs = np.empty(ticks)
    for i in range(warmup + ticks):
        rig(-i - 1)
        t0 = time.process_time_ns()
        rig(i)
        took = time.process_time_ns() - t0
        if i >= warmup:
            costs[i - warmup] = took / 1e3
    rate = RATE_HZ.get(name, CAMERA_HZ)
    median = float(np.median(costs))
    return {
        "service": name,
        "ticks": ticks,
        "median_us": median,
        "p99_us": float(np.percentile(costs, 99)),
        "mean_us": float(costs.mean()),
        "rate_hz": rate,
        "core_percent": float(costs.mean()) * rate / 1e4,
        "check": check(),
    }


def profile(name: str, ticks: int, sort: str, limit: int) -> str:
    """cProfile over ``ticks`` ticks of one rig (inputs built outside the profile)."""
    rig, _check = RIGS[name]()
    for i in range(100):
        rig(-i - 1)
        rig(i)
    prof = cProfile.Profile()
    for i in range(100, 100 + ticks):
        rig(-i - 1)
        prof.enable()
        rig(i)
        prof.disable()
    out = io.StringIO()
    pstats.Stats(prof, stream=out).strip_dirs().sort_stats(sort).print_stats(limit)
    return out.getvalue()


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--services", default=",".join(RIGS), help="comma-separated rigs")
    p.add_argument("--ticks", type=int, default=2000)
    p.add_argument("--json", action="store_true", help="one JSON line per service")
    p.add_argument("--profile", metavar="SERVICE", choices=list(RIGS))
    p.add_argument("--sort", default="cumulative", help="pstats sort key for --profile")
    p.add_argument("--limit", type=int, default=40, help="rows printed by --profile")
    args = p.parse_args(argv)
    if args.profile:
        print(profile(args.profile, args.ticks, args.sort, args.limit))
        return
    for name in args.services.split(","):
        r = measure(name, args.ticks)
        if args.json:
            print(json.dumps(r), flush=True)
        else:
            print(
                f"{name:17s} median {r['median_us']:8.1f} µs  p99 {r['p99_us']:8.1f} µs  "
                f"{r['core_percent']:5.1f} % of a core at {r['rate_hz']:.0f} Hz  ({r['check']})",
                flush=True,
            )


if __name__ == "__main__":
    main()
