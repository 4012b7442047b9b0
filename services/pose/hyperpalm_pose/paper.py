"""The paper's method, as published: landmark centroid, k-NN cloud, least-squares plane."""

from __future__ import annotations

import numpy as np

from hyperpalm_pose.estimator import PoseEstimator, PoseResult
from hyperpalm_pose.geometry import (
    F64,
    MIDDLE_MCP,
    WRIST,
    frame_from_axes,
    normalize,
    palm_normal_sign,
)
from hyperpalm_pose.nodepth import estimate_without_depth
from hyperpalm_pose.registry import register
from hyperpalm_pose.windows import sample_windows
from hyperpalm_schemas.camera_model import Intrinsics

CLOUD_POINTS = 2000
"""The paper grows a cloud of about 2,000 depth points around the landmarks."""


class PaperEstimator(PoseEstimator):
    """HyperPalm's published estimator; stateless."""

    method = "paper"

    def __init__(self, cloud_points: int = CLOUD_POINTS, window_half: int = 10) -> None:
        self.k = max(3, cloud_points // 21)
        self.window_half = window_half

    def estimate(
        self,
        landmarks_px: F64,
        depth_m: np.ndarray | None,
        intrinsics: Intrinsics,
        world_m: F64 | None = None,
        stamp_s: float | None = None,
    ) -> PoseResult | None:
        uv = np.asarray(landmarks_px, dtype=np.float64)[:, :2]
        if depth_m is None:
            return estimate_without_depth(uv, intrinsics, world_m, self.method)
        h, w = depth_m.shape
        inside = (uv[:, 0] >= 0) & (uv[:, 0] < w) & (uv[:, 1] >= 0) & (uv[:, 1] < h)
        ui = np.clip(np.rint(uv[:, 0]).astype(int), 0, w - 1)
        vi = np.clip(np.rint(uv[:, 1]).astype(int), 0, h - 1)
        z = np.where(inside, depth_m[vi, ui], 0.0).astype(np.float64)
        valid = z > 0
        if valid.sum() < 4:
            return estimate_without_depth(uv, intrinsics, world_m, self.method)
        lm3 = intrinsics.deproject(uv[:, 0], uv[:, 1], z)
        position = lm3[valid].mean(axis=0)

        # k nearest depth points (3-D) to each landmark, from a window around it.
        uu, vv, zz = sample_windows(depth_m, uv[valid], self.window_half)
        pts = intrinsics.deproject(uu.astype(np.float64), vv.astype(np.float64), zz)
        d2 = np.sum((pts - lm3[valid][:, None, :]) ** 2, axis=-1)
        d2[zz <= 0] = np.inf
        k = min(self.k, d2.shape[1])
        nearest = np.argpartition(d2, k - 1, axis=1)[:, :k]
        chosen = np.take_along_axis(d2, nearest, 1) < np.inf
        cloud = np.take_along_axis(pts, nearest[..., None], 1)[chosen]
        if len(cloud) < 10:
            return estimate_without_depth(uv, intrinsics, world_m, self.method)

        # z = a x + b y + c by the left pseudo-inverse (A^T A)^-1 A^T.
        a_mat = np.column_stack([cloud[:, 0], cloud[:, 1], np.ones(len(cloud))])
        coef = np.linalg.solve(a_mat.T @ a_mat, a_mat.T @ cloud[:, 2])
        normal = normalize(np.array([coef[0], coef[1], -1.0]))

        # The normal's sign and the in-plane angle come from the landmarks.
        ref = palm_normal_sign(lm3) if valid[[0, 5, 9, 17]].all() else np.array([0.0, 0.0, -1.0])
        if np.dot(normal, ref) < 0:
            normal = -normal
        ends = lm3[[WRIST, MIDDLE_MCP]]
        if not valid[[WRIST, MIDDLE_MCP]].all():
            rays = intrinsics.rays(uv[[WRIST, MIDDLE_MCP]])
            c = coef[2]
            ends = rays * (c / (1.0 - coef[0] * rays[:, 0] - coef[1] * rays[:, 1]))[:, None]
        rotation = frame_from_axes(ends[1] - ends[0], normal)
        quality = float(valid.mean())
        return PoseResult(position, rotation, quality, True, self.method, {"cloud": len(cloud)})


@register("paper")
def _paper(**options: float | bool) -> PaperEstimator:
    # The published method has nothing to tune; options are the robust estimator's.
    return PaperEstimator()
