"""The driver interface: a frame source that opens, grabs and closes."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from hyperpalm_schemas.camera_model import Intrinsics
from hyperpalm_schemas.control import InputSource


@dataclass(frozen=True)
class Capture:
    """One frame: BGR pixels, depth in sensor units aligned to them (or None), capture stamp."""

    color: np.ndarray
    depth: np.ndarray | None
    stamp_ns: int


class DriverUnavailable(RuntimeError):
    """The driver's SDK or device is missing; a caller trying several drivers moves on."""


@dataclass(frozen=True)
class CameraDevice:
    """What a device driver needs to know about the stream it opens."""

    width: int = 640
    height: int = 480
    fps: float = 30.0
    serial: str = ""
    """RealSense serial number; empty = the first device."""
    webcam_index: int = 0
    hfov_deg: float = 65.0
    """Webcam horizontal field of view, for its estimated intrinsics."""
    reconnect_s: float = 1.0
    timeout_ms: int = 1000
    """Frame wait before the device counts as lost."""


class CameraDriver(Protocol):
    """A frame source. ``paced`` sources return at once and the caller sets the rate.

    ``input_source`` is the one statement of whether the frames show a real hand (``LIVE``)
    or are made up or recorded (``SYNTHETIC``); the hand camera puts it in every CameraInfo,
    and real servos refuse commands derived from synthetic frames.
    """

    name: str
    paced: bool
    input_source: InputSource

    def open(self) -> Intrinsics:
        """Start streaming; raise DriverUnavailable if there is nothing to stream from."""
        ...

    def grab(self) -> Capture | None:
        """The next frame; None on a timeout or while the device is gone."""
        ...

    def close(self) -> None: ...
