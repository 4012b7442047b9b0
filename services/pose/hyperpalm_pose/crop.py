"""Cut the depth image down to the hand before converting it to metres.

The estimators read a few hundred depth pixels around the landmarks; converting the whole
640x480 frame to float metres costs more than the reads. Cropping to the landmarks' bounding
box (plus a margin wider than any estimator's sampling window) and shifting the principal
point by the crop's corner gives the same 3-D points: u - cx is unchanged.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from hyperpalm_pose.geometry import F64
from hyperpalm_schemas.camera_model import Intrinsics

MARGIN_PX = 24
"""Beyond the landmarks' bounding box: wider than the paper method's 10-pixel windows."""


def crop_to_hand(
    uv: F64, depth: np.ndarray, depth_scale_m: float, k: Intrinsics, margin_px: int = MARGIN_PX
) -> tuple[F64, np.ndarray, Intrinsics]:
    """(landmark pixels, depth in metres, intrinsics) of the crop around the hand.

    ``depth`` is the raw frame (any dtype) and ``k`` its intrinsics; landmarks outside the
    image stay outside the crop, as they were outside the frame.
    """
    h, w = depth.shape
    finite = uv[np.isfinite(uv).all(axis=1)]
    if len(finite) == 0:
        return uv, depth.astype(np.float32) * np.float32(depth_scale_m), k
    lo = np.floor(finite.min(axis=0)).astype(np.int64) - margin_px
    hi = np.ceil(finite.max(axis=0)).astype(np.int64) + margin_px + 1
    x0, y0 = int(np.clip(lo[0], 0, w - 1)), int(np.clip(lo[1], 0, h - 1))
    x1, y1 = int(np.clip(hi[0], x0 + 1, w)), int(np.clip(hi[1], y0 + 1, h))
    metres = depth[y0:y1, x0:x1].astype(np.float32) * np.float32(depth_scale_m)
    shifted = replace(k, cx=k.cx - x0, cy=k.cy - y0, width=x1 - x0, height=y1 - y0)
    return uv - np.array([x0, y0], dtype=np.float64), metres, shifted
