"""A stand-in for the slice of pyrealsense2 the driver uses, recording what it was asked (tests)."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any, ClassVar

import numpy as np

stream = SimpleNamespace(color="color", depth="depth")
format = SimpleNamespace(bgr8="bgr8", z16="z16")
camera_info = SimpleNamespace(serial_number="serial_number")
timestamp_domain = SimpleNamespace(
    hardware_clock="hardware_clock", system_time="system_time", global_time="global_time"
)


class Frame:
    def __init__(self, data: np.ndarray, stamp_ms: float = 0.0, domain: str = "hardware_clock"):
        self.data = data
        self.stamp_ms = stamp_ms
        self.domain = domain

    def __bool__(self) -> bool:
        return True

    def get_data(self) -> np.ndarray:
        return self.data

    def get_timestamp(self) -> float:
        return self.stamp_ms

    def get_frame_timestamp_domain(self) -> str:
        return self.domain


class Frameset:
    def __init__(self, color: Frame, depth: Frame | None, aligned: bool = False):
        self.color, self.depth, self.aligned = color, depth, aligned

    def get_color_frame(self) -> Frame:
        return self.color

    def get_depth_frame(self) -> Frame | None:
        return self.depth


class Device:
    def __init__(self, serial: str):
        self.serial = serial

    def get_info(self, what: str) -> str:
        assert what == camera_info.serial_number
        return self.serial

    def first_depth_sensor(self) -> Any:
        return SimpleNamespace(get_depth_scale=lambda: SDK.depth_scale)


class SDK:
    """Shared state of the fake: attached devices, queued frames, calls made."""

    devices: ClassVar[list[str]] = []
    frames: ClassVar[list[Frameset | Exception]] = []
    depth_scale = 0.001
    started: ClassVar[list[dict[str, Any]]] = []
    stopped = 0
    intrinsics = SimpleNamespace(width=640, height=480, fx=615.0, fy=616.0, ppx=321.5, ppy=239.0)

    @classmethod
    def reset(cls) -> None:
        cls.devices, cls.frames, cls.started, cls.stopped = [], [], [], 0


class context:
    def query_devices(self) -> list[Device]:
        return [Device(s) for s in SDK.devices]


class config:
    def __init__(self) -> None:
        self.device = ""
        self.streams: list[tuple[Any, ...]] = []

    def enable_device(self, serial: str) -> None:
        self.device = serial

    def enable_stream(self, *args: Any) -> None:
        self.streams.append(args)


class pipeline:
    def __init__(self, _ctx: context):
        self.serial = ""

    def start(self, cfg: config) -> Any:
        if cfg.device not in SDK.devices:
            raise RuntimeError("No device connected")
        self.serial = cfg.device
        SDK.started.append({"device": cfg.device, "streams": list(cfg.streams)})
        profile = SimpleNamespace(
            as_video_stream_profile=lambda: SimpleNamespace(get_intrinsics=lambda: SDK.intrinsics)
        )
        return SimpleNamespace(get_stream=lambda _s: profile, get_device=lambda: Device(cfg.device))

    def wait_for_frames(self, timeout_ms: int) -> Frameset:
        if self.serial not in SDK.devices or not SDK.frames:
            raise RuntimeError(f"Frame didn't arrive within {timeout_ms}")
        item = SDK.frames.pop(0)
        if isinstance(item, Exception):
            raise item
        return item

    def stop(self) -> None:
        SDK.stopped += 1


class align:
    def __init__(self, to: str):
        assert to == stream.color

    def process(self, frames: Frameset) -> Frameset:
        # Stand-in for reprojection: aligned depth is marked by adding 1 to every pixel.
        assert frames.depth is not None
        return Frameset(frames.color, Frame(frames.depth.data + 1), aligned=True)


class hole_filling_filter:
    def process(self, frame: Frame) -> Frame:
        data = frame.data.copy()
        data[data == 1] = 7  # holes (0, then +1 from align) get a neighbour-like value
        return Frame(data)


def frameset(stamp_ms: float = 0.0, domain: str = "hardware_clock") -> Frameset:
    color = np.full((480, 640, 3), 40, np.uint8)
    depth = np.full((480, 640), 500, np.uint16)
    depth[:10, :10] = 0
    return Frameset(Frame(color, stamp_ms, domain), Frame(depth, stamp_ms, domain))
