"""Intel RealSense D435 through pyrealsense2: colour + depth aligned to colour, reconnecting.

All SDK calls go through the ``rs`` module object given to the driver, so tests can pass a
fake module and exercise everything up to the SDK boundary.
"""

from __future__ import annotations

import contextlib
import logging
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from hyperpalm_camera_drivers.base import CameraDevice, Capture, DriverUnavailable
from hyperpalm_schemas.camera_model import Intrinsics
from hyperpalm_schemas.control import InputSource

log = logging.getLogger("hyperpalm.camera.realsense")


def import_sdk() -> Any:
    """pyrealsense2, or DriverUnavailable when it (or libusb under it) is missing."""
    try:
        import pyrealsense2 as rs  # type: ignore[import-not-found, unused-ignore]
    except (ImportError, OSError) as exc:
        raise DriverUnavailable(f"pyrealsense2 not importable: {exc}") from exc
    return rs


class RealSenseDriver:
    """Streams bgr8 colour and z16 depth, aligns depth to colour, survives unplugging."""

    name = "realsense"
    paced = False
    input_source = InputSource.LIVE

    def __init__(
        self,
        settings: CameraDevice,
        rs: Any | None = None,
        with_depth: bool = True,
        hole_filling: bool = False,
        sleep: Callable[[float], None] = time.sleep,
        monotonic: Callable[[], float] = time.monotonic,
    ) -> None:
        self.settings = settings
        self._rs = rs
        self.with_depth = with_depth
        self.hole_filling = hole_filling
        self._sleep = sleep
        self._monotonic = monotonic
        self._pipe: Any = None
        self._align: Any = None
        self._holes: Any = None
        self._serial = settings.serial
        self._retry_at = 0.0
        self.reconnects = 0
        self.intrinsics: Intrinsics | None = None

    @property
    def connected(self) -> bool:
        return self._pipe is not None

    def serials(self) -> list[str]:
        rs = self._sdk()
        return [d.get_info(rs.camera_info.serial_number) for d in rs.context().query_devices()]

    def _sdk(self) -> Any:
        if self._rs is None:
            self._rs = import_sdk()
        return self._rs

    def open(self) -> Intrinsics:
        serials = self.serials()
        if not serials:
            raise DriverUnavailable("no RealSense device attached")
        if self.settings.serial and self.settings.serial not in serials:
            raise DriverUnavailable(f"RealSense {self.settings.serial} not among {serials}")
        return self._start(self.settings.serial or serials[0])

    def _start(self, serial: str) -> Intrinsics:
        rs = self._sdk()
        self._serial = serial
        s = self.settings
        fps = round(s.fps)
        cfg = rs.config()
        cfg.enable_device(self._serial)
        cfg.enable_stream(rs.stream.color, s.width, s.height, rs.format.bgr8, fps)
        if self.with_depth:
            cfg.enable_stream(rs.stream.depth, s.width, s.height, rs.format.z16, fps)
        pipe = rs.pipeline(rs.context())
        profile = pipe.start(cfg)
        color = profile.get_stream(rs.stream.color).as_video_stream_profile().get_intrinsics()
        scale = 0.001
        if self.with_depth:
            scale = float(profile.get_device().first_depth_sensor().get_depth_scale())
            self._align = rs.align(rs.stream.color)
            self._holes = rs.hole_filling_filter() if self.hole_filling else None
        self._pipe = pipe
        self.intrinsics = Intrinsics(
            width=int(color.width),
            height=int(color.height),
            fx=float(color.fx),
            fy=float(color.fy),
            cx=float(color.ppx),
            cy=float(color.ppy),
            has_depth=self.with_depth,
            depth_scale_m=scale,
        )
        log.info("RealSense %s streaming %dx%d@%d", self._serial, s.width, s.height, fps)
        return self.intrinsics

    def grab(self) -> Capture | None:
        if self._pipe is None and not self._reconnect():
            return None
        rs = self._sdk()
        try:
            frames = self._pipe.wait_for_frames(self.settings.timeout_ms)
        except RuntimeError as exc:  # the SDK reports both timeouts and unplugging this way
            log.warning("RealSense %s lost (%s); reconnecting", self._serial, exc)
            self._drop()
            return None
        stamp = time.time_ns()
        depth: np.ndarray | None = None
        if self.with_depth:
            frames = self._align.process(frames)
            d = frames.get_depth_frame()
            if not d:
                return None
            if self._holes is not None:
                d = self._holes.process(d)
            depth = np.array(d.get_data(), dtype=np.uint16, copy=True)
        c = frames.get_color_frame()
        if not c:
            return None
        domain = c.get_frame_timestamp_domain()
        if domain in (rs.timestamp_domain.global_time, rs.timestamp_domain.system_time):
            stamp = int(c.get_timestamp() * 1e6)  # ms on the host clock at exposure
        # Copy: the SDK recycles its frame buffers once the frame object goes away.
        color = np.array(c.get_data(), dtype=np.uint8, copy=True)
        return Capture(color, depth, stamp)

    def _reconnect(self) -> bool:
        now = self._monotonic()
        if now < self._retry_at:
            self._sleep(self._retry_at - now)
        self._retry_at = self._monotonic() + self.settings.reconnect_s
        try:
            serials = self.serials()
            if not self._serial and serials:  # never opened, no serial asked for: take any
                self._serial = serials[0]
            if self._serial not in serials:
                return False
            self._start(self._serial)
        except (RuntimeError, DriverUnavailable) as exc:
            log.info("RealSense reconnect failed: %s", exc)
            self._drop()
            return False
        self.reconnects += 1
        return True

    def _drop(self) -> None:
        if self._pipe is not None:
            with contextlib.suppress(RuntimeError):  # already gone with the device
                self._pipe.stop()
        self._pipe = None

    def close(self) -> None:
        self._drop()
