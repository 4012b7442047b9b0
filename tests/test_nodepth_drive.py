"""A webcam without depth drives the simulated robot: playback of colour-only frames through
the real camera, gesture, pose, modes, gait and servo bridge (MuJoCo) services.

The frames are the demo session's hand (Three to arm, Open, then the hand moves right)
rendered to a folder of colour images with no depth files, so the camera's playback driver
declares no depth. All services tick in one process on a MemoryBus, on the wall clock (their
headers carry it); the interlock's rate and latency bounds are relaxed so a loaded machine
tests the no-depth path, not its own speed.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import cv2
import numpy as np
import pytest

pytest.importorskip("mujoco")

from hyperpalm_camera.drivers.demo import DemoDriver
from hyperpalm_camera.service import CameraService
from hyperpalm_camera.settings import CameraSettings
from hyperpalm_gait.service import GaitService
from hyperpalm_gait.settings import GaitSettings
from hyperpalm_gesture.service import GestureService
from hyperpalm_gesture.settings import GestureSettings
from hyperpalm_modes.service import ModesService
from hyperpalm_modes.settings import ModesSettings
from hyperpalm_pose.service import PoseService
from hyperpalm_pose.settings import PoseSettings
from hyperpalm_runtime.bus import MemoryBus
from hyperpalm_schemas import (
    BodyCommand,
    BodyState,
    HandPose,
    Message,
    ModeState,
    decode,
    keys,
)
from hyperpalm_servo_bridge.drivers.sim import SimDriver
from hyperpalm_servo_bridge.service import ServoBridgeService
from hyperpalm_servo_bridge.settings import ServoBridgeSettings

pytestmark = pytest.mark.slow
M = TypeVar("M", bound=Message)

FPS = 30.0
SESSION_S = 11.5
"""A fist (4 s), One (2.5 s), Open held (1.5 s), Open towards the camera (1 s) and held there
(2.5 s): the demo session's linear part, up to its first walk forward."""


def colour_only_playback(folder: Path) -> Path:
    demo = DemoDriver(CameraSettings(driver="demo", fps=FPS))
    for i in range(int(SESSION_S * FPS)):
        capture = demo.grab()
        assert capture is not None
        cv2.imwrite(str(folder / f"{i:04d}.jpg"), capture.color)
    return folder


def test_depthless_playback_engages_and_drives_the_sim_robot(tmp_path: Path) -> None:
    bus = MemoryBus("hp1")
    camera = CameraService(
        bus,
        CameraSettings(driver="playback", playback_path=colour_only_playback(tmp_path), fps=FPS),
        threaded=False,
    )
    assert not camera.intrinsics.has_depth
    gesture = GestureService(bus, GestureSettings())
    pose = PoseService(bus, PoseSettings())
    modes = ModesService(
        bus, ModesSettings(min_input_hz=3.0, max_latency_ms=1500.0), probe_clock=False
    )
    gait = GaitService(bus, GaitSettings())
    bridge = ServoBridgeService(
        bus, ServoBridgeSettings(driver="sim"), driver=SimDriver(camera_max_fps=0.0)
    )
    kept: dict[str, list[bytes]] = {}
    watched = (keys.HAND_POSE, keys.MODE_STATE, keys.BODY_COMMAND, keys.BODY_STATE)

    def keeper(name: str) -> Callable[[str, bytes], None]:
        return lambda _key, payload: kept.setdefault(name, []).append(payload)

    for topic in watched:
        bus.subscribe_raw(topic.pattern(bus.robot), keeper(topic.name))

    def messages(topic: keys.Topic[M]) -> list[M]:
        return [decode(p, topic.message) for p in kept.get(topic.name, [])]

    # The robot side first, until the bridge says ready, so the session's fist and One come after.
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline:
        for svc in (modes, gait, bridge):
            svc.tick(time.time_ns())
        if modes.clutch.interlock.robot_ready(time.time_ns()):
            break
        time.sleep(0.01)
    frames = int(SESSION_S * FPS)
    next_frame = time.monotonic()
    for _ in range(frames):
        # One camera frame through perception, then the 100 Hz side until the next is due.
        now = time.time_ns()
        camera.tick(now)
        gesture.tick(time.time_ns())
        pose.tick(time.time_ns())
        next_frame += 1.0 / FPS
        while True:
            for svc in (modes, gait, bridge):
                svc.tick(time.time_ns())
            if time.monotonic() >= next_frame:
                break
            time.sleep(min(0.01, max(0.0, next_frame - time.monotonic())))
        bus.sent.clear()  # colour frames: keep only the watched topics
    gesture.landmarker.close()

    poses: list[HandPose] = messages(keys.HAND_POSE)
    valid = [p for p in poses if p.valid]
    assert valid and not any(p.has_depth for p in valid)
    assert np.median([p.quality for p in valid]) >= ModesSettings().min_quality
    states: list[ModeState] = messages(keys.MODE_STATE)
    driving = [s for s in states if s.active]
    assert driving, f"never engaged: {[s.reason for s in states][-5:]}, {states[-1].blocked}"
    assert all(s.no_depth for s in driving)
    sent: list[BodyCommand] = messages(keys.BODY_COMMAND)
    commands = [c for c in sent if not c.stop]
    # hand towards the camera: walk forward (at the no-depth mode's smaller gain along the
    # camera axis, where depth from hand size is least certain)
    assert commands and max(c.vx_mps for c in commands) > 0.02
    body: list[BodyState] = messages(keys.BODY_STATE)
    moved = np.array(body[-1].position_m) - np.array(body[0].position_m)
    assert np.linalg.norm(moved[:2]) > 0.01, f"the robot did not walk: {moved}"
