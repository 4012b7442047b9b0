"""The shipped demo session drives from start to end: through the real camera (demo source),
gesture and pose services, every frame that shows the Open hand has a pose good enough for
modes to drive on. A frame under modes' quality bound for longer than its timeout stops the
mode, and the demo would show less than it says (this happened with a 45° yaw: the photo is
foreshortened, not turned, and MediaPipe's world landmarks disagree with the depth plane).
"""

from __future__ import annotations

import time
from collections.abc import Iterator

import pytest

from hyperpalm_camera.drivers.demo import DemoDriver
from hyperpalm_camera.service import CameraService
from hyperpalm_camera.settings import CameraSettings
from hyperpalm_gesture.service import GestureService
from hyperpalm_gesture.settings import GestureSettings
from hyperpalm_modes.settings import ModesSettings
from hyperpalm_pose.service import PoseService
from hyperpalm_pose.settings import PoseSettings
from hyperpalm_runtime.bus import MemoryBus
from hyperpalm_schemas import HandPose, decode, keys

pytestmark = pytest.mark.slow
FPS = 10.0  # the session is timed by frames, so a lower rate shows the same session


def session_poses() -> Iterator[tuple[str, float, HandPose | None]]:
    """(scripted photo, session time, the pose service's output) for every frame of one loop."""
    bus = MemoryBus("hp1")
    camera = CameraService(bus, CameraSettings(driver="demo", fps=FPS), threaded=False)
    driver = camera.driver
    assert isinstance(driver, DemoDriver)
    gesture = GestureService(bus, GestureSettings())
    pose = PoseService(bus, PoseSettings())
    out: list[HandPose] = []
    bus.subscribe_raw(
        keys.HAND_POSE.pattern(bus.robot), lambda _k, b: out.append(decode(b, HandPose))
    )
    for i in range(int(driver.script.duration_s * FPS)):
        now = time.time_ns()
        camera.tick(now)
        gesture.tick(now)
        pose.tick(now)
        sample = driver.last
        assert sample is not None
        yield sample.pose, i / FPS, out[-1] if out else None
        out.clear()


def test_every_open_frame_of_the_demo_session_is_drivable() -> None:
    min_quality = ModesSettings().min_quality
    open_frames, weak = 0, []
    for photo, t_s, hand in session_poses():
        if photo != "open":
            continue
        open_frames += 1
        if hand is None or not hand.valid or hand.quality < min_quality:
            weak.append((t_s, None if hand is None else (round(hand.quality, 2), hand.note)))
    print(f"demo session: {open_frames} Open frames, {len(weak)} under quality {min_quality}")
    assert open_frames > 200
    # A frame or two at a photo change is what modes' low-quality timeout is for; a run is not.
    assert len(weak) <= 2, weak
