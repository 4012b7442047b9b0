"""The one pinhole camera model: what ``CameraInfo`` carries, with projection (pure numpy).

Camera frame: x right, y down, z forward (out of the lens); pixel (u, v) = (column, row), with
integer coordinates at pixel centres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from hyperpalm_schemas.camera import CameraInfo

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole model of the colour stream; depth, when present, is aligned to it."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    has_depth: bool = False
    depth_scale_m: float = 0.001

    @classmethod
    def from_info(cls, info: CameraInfo) -> Intrinsics:
        return cls(
            info.width,
            info.height,
            info.fx,
            info.fy,
            info.cx,
            info.cy,
            info.has_depth,
            info.depth_scale_m,
        )

    def scaled_to(self, width: int, height: int) -> Intrinsics:
        """The same camera for an image resized to width x height (focal lengths and principal
        point scaled with it)."""
        sx, sy = width / self.width, height / self.height
        return Intrinsics(
            width,
            height,
            self.fx * sx,
            self.fy * sy,
            self.cx * sx,
            self.cy * sy,
            self.has_depth,
            self.depth_scale_m,
        )

    def deproject(self, u: F64, v: F64, z: F64) -> F64:
        """Pixels (u, v) at depth z (m) to camera-frame points, shape (..., 3)."""
        return np.stack([(u - self.cx) / self.fx * z, (v - self.cy) / self.fy * z, z], axis=-1)

    def rays(self, uv: F64) -> F64:
        """Unnormalised rays (z = 1) through pixels, shape (N, 3)."""
        return np.stack(
            [(uv[:, 0] - self.cx) / self.fx, (uv[:, 1] - self.cy) / self.fy, np.ones(len(uv))],
            axis=-1,
        )

    def project(self, p: F64) -> F64:
        """Camera-frame points (N, 3) to pixels (N, 2)."""
        z = p[:, 2]
        return np.stack([self.fx * p[:, 0] / z + self.cx, self.fy * p[:, 1] / z + self.cy], -1)


def intrinsics_from_fov(
    width: int, height: int, hfov_deg: float, has_depth: bool = False, depth_scale_m: float = 0.001
) -> Intrinsics:
    """Square pixels, principal point at the centre, focal length from the horizontal FOV."""
    fx = (width / 2) / math.tan(math.radians(hfov_deg) / 2)
    return Intrinsics(
        width, height, fx, fx, (width - 1) / 2, (height - 1) / 2, has_depth, depth_scale_m
    )
