"""The camera service: publishes colour, aligned depth and camera info from one driver.

Subscribes to ``keys.LANDMARKS`` (only their ``frame_seq``: with pacing on, a capture is held
or skipped while the hand landmarker is still busy with earlier frames, ``pacing.py``).
Publishes ``keys.COLOR`` (bgr8), ``keys.DEPTH`` (``frame_seq`` = the colour frame's header seq)
when the source has depth, and ``keys.CAMERA_INFO`` (with the driver's ``input_source``: live
or synthetic) at start and every ``info_period_s``. Every header is stamped with the capture
time.
"""

from __future__ import annotations

import time
from typing import ClassVar

from hyperpalm_camera.drivers.base import create_driver
from hyperpalm_camera.pacing import SourcePacer
from hyperpalm_camera.settings import CameraSettings
from hyperpalm_camera_drivers.base import CameraDriver, Capture
from hyperpalm_camera_drivers.capture import FrameSource
from hyperpalm_runtime.bus import Bus
from hyperpalm_runtime.placement import Core
from hyperpalm_runtime.service import Service, run_service
from hyperpalm_schemas import Header, HealthStatus, keys
from hyperpalm_schemas.camera import CameraInfo, ColorFrame, DepthFrame
from hyperpalm_schemas.camera_model import Intrinsics

REALTIME_PRIORITY = 8
"""SCHED_FIFO priority asked for where permitted (below the gait, 20, and the servo bridge, 12):
the publishing loop and the grab thread: a frame leaves as soon as it is captured."""

STALE_S = 1.0  # no frame for this long (unplugged, stalled) degrades health
LISTEN_WINDOW_S = 1.0
"""No landmarks heard for this long: no landmarker is pacing the camera, send every frame."""


class CameraService(Service):
    """Ticks when the grab thread has a new frame (or at idle_period_s to resend info)."""

    name: ClassVar[str] = "camera"
    rate_hz: ClassVar[float | None] = None
    idle_period_s: ClassVar[float] = 0.05

    def __init__(
        self,
        bus: Bus,
        settings: CameraSettings,
        driver: CameraDriver | None = None,
        intrinsics: Intrinsics | None = None,
        threaded: bool = True,
    ) -> None:
        super().__init__(bus)
        self.settings = settings
        self.fallback = ""  # why auto runs on the demo source; health stays degraded while so
        if driver is None:
            driver, intrinsics, self.fallback = create_driver(settings)
        self.driver = driver
        self.intrinsics = intrinsics if intrinsics is not None else driver.open()
        self.source = FrameSource(driver, settings.fps, threaded, on_frame=bus.wake.set)
        # With pacing on, an answer may release a held capture: it wakes the loop.
        self.landmarks = bus.latest(keys.LANDMARKS, wake=settings.pace_in_flight > 0)
        self.pacer: SourcePacer[Capture] = SourcePacer(
            settings.pace_in_flight,
            settings.pace_max_wait_ms / 1e3,
            settings.pace_timeout_s,
            LISTEN_WINDOW_S,
        )
        self._next_info_ns = 0
        self.last_stamp_ns = 0
        self._last_frame_s: float | None = None

    def tick(self, now_ns: int) -> None:
        if now_ns >= self._next_info_ns:
            self.publish_info()
            self._next_info_ns = now_ns + int(self.settings.info_period_s * 1e9)
        now_s = now_ns / 1e9
        answer = self.landmarks.take()
        if answer is not None:
            self.pacer.answered(answer.frame_seq, now_s)
        capture = self.source.poll()
        if capture is not None:
            self.pacer.hold(capture, now_s)
        ready = self.pacer.release(now_s)
        if ready is not None:
            self.pacer.sent(self.publish(ready), now_s)

    def _stamped(self, stamp_ns: int) -> Header:
        return self.header(stamp_ns).model_copy(update={"stamp_ns": stamp_ns})

    def publish(self, capture: Capture) -> int:
        """Send one capture: colour, then its depth carrying the colour frame's seq (returned)."""
        s, stamp = self.settings, capture.stamp_ns
        h, w = capture.color.shape[:2]
        color_header = self._stamped(stamp)
        self.bus.publish(
            keys.COLOR,
            ColorFrame(
                header=color_header, camera=s.name, encoding="bgr8", width=w, height=h,
                image=capture.color,
            ),
        )  # fmt: skip
        if capture.depth is not None:
            dh, dw = capture.depth.shape
            self.bus.publish(
                keys.DEPTH,
                DepthFrame(
                    header=self._stamped(stamp), camera=s.name, frame_seq=color_header.seq,
                    width=dw, height=dh, depth_scale_m=self.intrinsics.depth_scale_m,
                    depth=capture.depth,
                ),
            )  # fmt: skip
        self.last_stamp_ns = stamp
        self._last_frame_s = time.monotonic()
        return color_header.seq

    def publish_info(self) -> None:
        # A driver that reconnects (RealSense) may come back as another device: use its latest.
        latest = getattr(self.driver, "intrinsics", None)
        if isinstance(latest, Intrinsics):
            self.intrinsics = latest
        i = self.intrinsics
        self.bus.publish(
            keys.CAMERA_INFO,
            CameraInfo(
                header=self.header(), camera=self.settings.name, driver=self.driver.name,
                width=i.width, height=i.height, fx=i.fx, fy=i.fy, cx=i.cx, cy=i.cy,
                has_depth=i.has_depth, depth_scale_m=i.depth_scale_m, fps=self.settings.fps,
                input_source=self.driver.input_source,
            ),
        )  # fmt: skip

    def health(self) -> tuple[HealthStatus, str]:
        src = self.source
        detail = (
            f"{self.driver.name}: {src.captured} frames, {src.overwritten} dropped, "
            f"{self.pacer.skipped} skipped at source (landmarker busy)"
        )
        status = HealthStatus.OK
        if self._last_frame_s is None:
            status, detail = HealthStatus.DEGRADED, detail + " (no frame yet)"
        elif (silent_s := time.monotonic() - self._last_frame_s) > STALE_S:
            status, detail = HealthStatus.DEGRADED, detail + f" (no frame for {silent_s:.1f} s)"
        if self.fallback:
            # Only auto's stand-in for a missing camera degrades; driver=demo chosen on purpose
            # is healthy. The failed attempts go last: the detail is cut at 500 characters.
            return (
                HealthStatus.DEGRADED,
                f"demo source: auto found no camera; {detail}; {self.fallback}",
            )
        return status, detail

    def close(self) -> None:
        self.source.close()


def main() -> None:
    run_service(
        lambda bus: CameraService(bus, CameraSettings()),
        realtime_priority=REALTIME_PRIORITY,
        core=Core.PATH,
    )
