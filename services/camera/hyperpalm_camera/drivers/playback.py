"""Playback: a folder of colour images (with optional ``<stem>_depth.png``) or a video, looped.

The images are read in name order; a depth PNG is uint16 in ``depth_scale_m`` units and
aligned to its colour image. The service paces playback at ``fps``. Images of another size
than the stream are fitted keeping their aspect ratio (``frames.fit_color``). The intrinsics
are the source camera's when known, mapped through that fit: ``playback_intrinsics``, or an
``intrinsics.json`` in the folder (``{"fx": .., "fy": .., "cx": .., "cy": ..}``, in the
images' own pixels, taken from the first image's size); otherwise a pinhole of ``hfov_deg``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from hyperpalm_camera.drivers.base import register
from hyperpalm_camera.settings import CameraSettings
from hyperpalm_camera_drivers.base import Capture, DriverUnavailable
from hyperpalm_camera_drivers.fitting import fit_color, fit_depth, fit_of
from hyperpalm_schemas.camera_model import Intrinsics, intrinsics_from_fov
from hyperpalm_schemas.control import InputSource

IMAGE_SUFFIXES = {".png", ".jpg", ".jpeg", ".bmp"}
DEPTH_SUFFIX = "_depth.png"
INTRINSICS_FILE = "intrinsics.json"


def read_intrinsics_file(folder: Path) -> tuple[float, float, float, float] | None:
    """(fx, fy, cx, cy) from ``intrinsics.json`` in the folder, if there is one."""
    path = folder / INTRINSICS_FILE
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text())
        values = tuple(float(data[k]) for k in ("fx", "fy", "cx", "cy"))
    except (ValueError, KeyError, TypeError) as exc:
        raise DriverUnavailable(f"{path}: needs numbers fx, fy, cx, cy ({exc})") from exc
    if values[0] <= 0 or values[1] <= 0:
        raise DriverUnavailable(f"{path}: fx and fy must be positive")
    return values[0], values[1], values[2], values[3]


def list_frames(folder: Path) -> list[tuple[Path, Path | None]]:
    """(colour, depth or None) pairs in name order."""
    pairs = []
    for path in sorted(folder.iterdir()):
        if path.suffix.lower() not in IMAGE_SUFFIXES or path.name.endswith(DEPTH_SUFFIX):
            continue
        depth = path.with_name(path.stem + DEPTH_SUFFIX)
        pairs.append((path, depth if depth.is_file() else None))
    return pairs


class PlaybackDriver:
    """Loops over recorded frames; each ``grab`` returns the next one, stamped now."""

    name = "playback"
    paced = True
    input_source = InputSource.SYNTHETIC

    def __init__(self, settings: CameraSettings) -> None:
        self.settings = settings
        self._frames: list[tuple[Path, Path | None]] = []
        self._video: Any = None
        self.index = 0
        self.loops = 0

    def open(self) -> Intrinsics:
        import cv2

        s = self.settings
        path = s.playback_path
        if path is None or not path.exists():
            raise DriverUnavailable(f"playback path {path} does not exist")
        has_depth = False
        source_k = s.playback_intrinsics
        if path.is_dir():
            self._frames = list_frames(path)
            if not self._frames:
                raise DriverUnavailable(f"no images in {path}")
            has_depth = any(d is not None for _c, d in self._frames)
            source_k = source_k or read_intrinsics_file(path)
            first = cv2.imread(str(self._frames[0][0]), cv2.IMREAD_UNCHANGED)
            size = None if first is None else (first.shape[1], first.shape[0])
        else:
            self._video = cv2.VideoCapture(str(path))
            if not self._video.isOpened():
                raise DriverUnavailable(f"cannot open video {path}")
            size = (
                int(self._video.get(cv2.CAP_PROP_FRAME_WIDTH)),
                int(self._video.get(cv2.CAP_PROP_FRAME_HEIGHT)),
            )
        if source_k is not None and size is not None and min(size) > 0:
            fit = fit_of(size[0], size[1], s.width, s.height)
            return fit.intrinsics(source_k, s.width, s.height, has_depth, s.depth_scale_m)
        return intrinsics_from_fov(s.width, s.height, s.hfov_deg, has_depth, s.depth_scale_m)

    def grab(self) -> Capture | None:
        s = self.settings
        if self._video is not None:
            return self._grab_video()
        color_path, depth_path = self._frames[self.index]
        self._advance(len(self._frames))
        import cv2

        color = cv2.imread(str(color_path), cv2.IMREAD_COLOR)
        if color is None:
            return None
        depth: np.ndarray | None = None
        if depth_path is not None:
            raw = cv2.imread(str(depth_path), cv2.IMREAD_UNCHANGED)
            if raw is not None and raw.dtype == np.uint16 and raw.ndim == 2:
                depth = fit_depth(raw, s.width, s.height)
        return Capture(fit_color(color, s.width, s.height), depth, time.time_ns())

    def _grab_video(self) -> Capture | None:
        import cv2

        ok, image = self._video.read()
        if not ok:  # end of file: rewind and loop
            self._video.set(cv2.CAP_PROP_POS_FRAMES, 0)
            self.loops += 1
            self.index = 0
            ok, image = self._video.read()
            if not ok:
                return None
        self.index += 1
        return Capture(
            fit_color(image, self.settings.width, self.settings.height), None, time.time_ns()
        )

    def _advance(self, count: int) -> None:
        self.index += 1
        if self.index >= count:
            self.index = 0
            self.loops += 1

    def close(self) -> None:
        if self._video is not None:
            self._video.release()
        self._video = None


@register("playback")
def make(settings: CameraSettings) -> PlaybackDriver:
    return PlaybackDriver(settings)
