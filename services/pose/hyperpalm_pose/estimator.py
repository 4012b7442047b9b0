"""The estimator interface: landmarks and depth in, a ``PoseResult`` out."""

from __future__ import annotations

import abc
from dataclasses import dataclass, field

import numpy as np

from hyperpalm_pose.geometry import F64, R_REF
from hyperpalm_schemas.camera_model import Intrinsics
from hyperpalm_schemas.rotations import matrix_to_quat, matrix_to_rpy


@dataclass(frozen=True)
class PoseResult:
    """A 6D hand pose in the camera frame (x right, y down, z forward)."""

    position_m: F64
    """Palm reference point, metres (shape 3)."""
    rotation: F64
    """Hand axes as columns (x, y=towards the fingers, z=palm normal), shape (3, 3)."""
    quality: float
    """0..1: how much to trust this frame; below ``DRIVE_QUALITY`` (0.5) it must not drive."""
    has_depth: bool
    method: str
    details: dict[str, float] = field(default_factory=dict)
    track: int = 0
    """Changes when continuity restarts: motion across a change is not the hand's."""
    note: str = ""
    """Why the quality is low ('' when nothing is wrong)."""

    @property
    def quaternion_wxyz(self) -> F64:
        return matrix_to_quat(self.rotation)

    @property
    def euler_deg(self) -> F64:
        """(roll, pitch, yaw) of the hand relative to palm-facing-camera, fingers-up."""
        return np.degrees(matrix_to_rpy(self.rotation @ R_REF.T))


class PoseEstimator(abc.ABC):
    """Landmarks (+ depth) to pose. May keep state between frames; ``reset()`` starts a track."""

    method: str

    @abc.abstractmethod
    def estimate(
        self,
        landmarks_px: F64,
        depth_m: np.ndarray | None,
        intrinsics: Intrinsics,
        world_m: F64 | None = None,
        stamp_s: float | None = None,
    ) -> PoseResult | None:
        """Pose of the hand, or None if it cannot be estimated from this frame.

        ``landmarks_px``: (21, 2) pixels; ``depth_m``: (H, W) float32 metres aligned to colour,
        0 = no data, or None without a depth camera; ``world_m``: MediaPipe world landmarks
        (21, 3), used only without depth; ``stamp_s``: capture time for the filters (default:
        frames counted at 30 fps).
        """

    def reset(self) -> None:
        """Forget any per-track state (filters, reference palm)."""
