"""The demo source: the scripted hand session rendered from shipped photos, with depth.

Time in the session advances by one frame period per ``grab``, so the session plays the
same way however the process is scheduled; the service paces grabs at ``fps``.
"""

from __future__ import annotations

import time

from hyperpalm_camera.demo_render import DemoRenderer, load_photos
from hyperpalm_camera.demo_script import DemoScript, Sample, load_script
from hyperpalm_camera.drivers.base import register
from hyperpalm_camera.settings import CameraSettings
from hyperpalm_camera_drivers.base import Capture
from hyperpalm_schemas.camera_model import Intrinsics, intrinsics_from_fov
from hyperpalm_schemas.control import InputSource

DEMO_HFOV_DEG = 69.4  # a D435 colour camera, so the demo looks like the paper's setup


class DemoDriver:
    """Frames of the demo session; ``last`` says what the latest frame shows."""

    name = "demo"
    paced = True
    input_source = InputSource.SYNTHETIC

    def __init__(self, settings: CameraSettings) -> None:
        self.settings = settings
        self.photos = load_photos()
        self.script: DemoScript = load_script(settings.demo_script, set(self.photos))
        self.intrinsics = intrinsics_from_fov(
            settings.width, settings.height, DEMO_HFOV_DEG, has_depth=True, depth_scale_m=0.001
        )
        self.renderer = DemoRenderer(
            self.intrinsics, self.photos, self.script.hand_span_m, self.script.background_m
        )
        self.frames = 0
        self.last: Sample | None = None

    def open(self) -> Intrinsics:
        return self.intrinsics

    def grab(self) -> Capture | None:
        sample = self.script.at(self.frames / self.settings.fps)
        self.frames += 1
        color, depth, _mask = self.renderer.render(sample.pose, sample.state)
        self.last = sample
        return Capture(color, depth, time.time_ns())

    def close(self) -> None:
        pass


@register("demo")
def make(settings: CameraSettings) -> DemoDriver:
    return DemoDriver(settings)
