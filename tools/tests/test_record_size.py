"""A recording of the hand camera at a true 30 Hz fits the 40 MB a minute budget.

The camera service with its demo driver is ticked at 30 Hz in simulated time (so the rate
does not depend on the machine's load) and each colour frame gets fresh sensor noise, as a
real camera's does (the demo alone repeats frames, which chunk compression stores nearly
free). The rest of a session's keys (a real 30 Hz recording's robot and hand keys, with their
JSON and Foxglove channels and MCAP's per-message records and indexes) took 13.4 MB a minute
in ``bench/record_size.py --sensor-noise 2.5`` (33.3 in all, less this camera-only 19.9);
the camera's share must leave them that room.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from hyperpalm_camera.drivers.demo import DemoDriver
from hyperpalm_camera.service import CameraService
from hyperpalm_camera.settings import CameraSettings
from hyperpalm_camera_drivers.base import Capture
from hyperpalm_runtime.bus import MemoryBus
from hyperpalm_schemas import keys
from hyperpalm_tools.mcap_io import McapRecorder, RecordOptions, read_recording

BUDGET_MB_PER_MIN = 40.0
OTHER_KEYS_MB_PER_MIN = 14.0
"""Room left for every non-camera key (13.4 MB a minute measured, see the module doc)."""
SECONDS = 4.0  # two depth frames at the default 0.5 Hz: the minute's average rate
FPS = 30.0


class _NoisyDemo(DemoDriver):
    def __init__(self, settings: CameraSettings) -> None:
        super().__init__(settings)
        self.rng = np.random.default_rng(5)

    def grab(self) -> Capture | None:
        capture = super().grab()
        assert capture is not None
        noisy = capture.color + self.rng.normal(0.0, 2.5, capture.color.shape)
        color = np.clip(noisy, 0, 255).astype(np.uint8)
        return dataclasses.replace(capture, color=color)


def _record_camera(path: Path, options: RecordOptions) -> int:
    settings = CameraSettings(driver="demo", fps=FPS, width=640, height=480)
    driver = _NoisyDemo(settings)
    bus = MemoryBus()
    service = CameraService(bus, settings, driver, driver.open(), threaded=False)
    with open(path, "wb") as f:
        rec = McapRecorder(f, options)
        for i in range(int(SECONDS * FPS)):
            t = 1_800_000_000_000_000_000 + int(i * 1e9 / FPS)
            service.tick(t)
            for key, payload in bus.sent:
                rec.write(key, payload, log_time_ns=t)
            bus.sent.clear()
        rec.finish()
    return path.stat().st_size


def test_thirty_hz_camera_fits_the_budget_with_room_for_the_rest(tmp_path: Path) -> None:
    path = tmp_path / "camera.mcap"
    size = _record_camera(path, RecordOptions())
    mb_per_min = size / 1e6 * 60 / SECONDS
    print(f"{SECONDS:.0f} s of 30 Hz colour + depth: {size / 1e6:.2f} MB, {mb_per_min:.1f} MB/min")
    assert mb_per_min + OTHER_KEYS_MB_PER_MIN < BUDGET_MB_PER_MIN
    back = [m.key for m in read_recording(path)]
    assert back.count(keys.COLOR.key("hp1")) == SECONDS * FPS  # every frame is kept
    assert back.count(keys.DEPTH.key("hp1")) == 2


def test_every_depth_frame_would_not_fit(tmp_path: Path) -> None:
    """The measure can fail: keeping all 30 depth frames a second (``depth_hz=0``) is far
    over the budget, which is why depth is kept at 0.5 Hz."""
    size = _record_camera(tmp_path / "all_depth.mcap", RecordOptions(depth_hz=0))
    assert size / 1e6 * 60 / SECONDS > BUDGET_MB_PER_MIN
