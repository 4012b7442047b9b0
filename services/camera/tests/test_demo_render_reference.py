"""The demo renderer's in-place compositing draws the very pixels and depths of the plain
numpy expressions it replaced, over the whole demo session."""

from __future__ import annotations

import math

import numpy as np

from hyperpalm_camera.demo_render import DEPTH_NOISE_AT_1M, DemoRenderer, load_photos
from hyperpalm_camera.demo_script import HandState, load_script
from hyperpalm_schemas.camera_model import intrinsics_from_fov
from hyperpalm_schemas.rotations import axis_rotation


class ReferenceRenderer(DemoRenderer):
    """The expressions as they were: every step a new array."""

    def _to_units(self, depth_m: np.ndarray, noise: np.ndarray) -> np.ndarray:
        noisy = depth_m + noise * (DEPTH_NOISE_AT_1M * depth_m * depth_m)
        return np.clip(noisy / self.intr.depth_scale_m, 0, 65535).astype(np.uint16)

    def _hand_plane(self, s: HandState, x0: int, y0: int, x1: int, y1: int) -> np.ndarray:
        i = self.intr
        yaw, pitch = math.radians(s.yaw_deg), math.radians(s.pitch_deg)
        n = axis_rotation(0, pitch) @ axis_rotation(1, yaw) @ np.array([0.0, 0.0, -1.0])
        p0 = np.array([s.x_m, s.y_m, s.z_m])
        xs = (np.arange(x0, x1, dtype=np.float32) - i.cx) / i.fx
        ys = (np.arange(y0, y1, dtype=np.float32) - i.cy) / i.fy
        denom = n[0] * xs[None, :] + n[1] * ys[:, None] + n[2]
        return (float(n @ p0) / denom).astype(np.float32)

    def render(self, pose: str, s: HandState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        import cv2

        photo = self.photos[pose]
        i = self.intr
        m = self.transform(photo, s)
        side = photo.image.shape[1]
        corners = m @ np.array([[0, 0, 1], [side, 0, 1], [0, side, 1], [side, side, 1]]).T
        x0, y0 = np.floor(corners.min(axis=1)).astype(int)
        x1, y1 = np.ceil(corners.max(axis=1)).astype(int)
        x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, i.width), min(y1, i.height)
        k = self.frame % len(self._walls)
        self.frame += 1
        color = self.background.copy()
        depth = self._walls[k].copy()
        mask = np.zeros((i.height, i.width), bool)
        if x1 > x0 and y1 > y0:
            roi = m.copy()
            roi[:, 2] -= (x0, y0)
            size = (x1 - x0, y1 - y0)
            img = cv2.warpAffine(photo.image, roi, size, flags=cv2.INTER_LINEAR)
            alpha = cv2.warpAffine(photo.alpha, roi, size, flags=cv2.INTER_LINEAR)[..., None]
            hand = cv2.warpAffine(photo.mask, roi, size, flags=cv2.INTER_NEAREST) > 127
            box = (slice(y0, y1), slice(x0, x1))
            back = color[box].astype(np.float32)
            color[box] = (back + alpha * (img.astype(np.float32) - back)).astype(np.uint8)
            plane = self._to_units(self._hand_plane(s, x0, y0, x1, y1), self._noise[k][box])
            depth[box] = np.where(hand, plane, depth[box])
            mask[box] = hand
        return color, depth, mask


def test_frames_equal_the_reference_over_the_session() -> None:
    photos = load_photos()
    script = load_script(None, set(photos))
    intr = intrinsics_from_fov(640, 480, 69.4, has_depth=True, depth_scale_m=0.001)
    fast = DemoRenderer(intr, photos, script.hand_span_m, script.background_m)
    ref = ReferenceRenderer(intr, photos, script.hand_span_m, script.background_m)
    for w_fast, w_ref in zip(fast._walls, ref._walls, strict=True):
        np.testing.assert_array_equal(w_fast, w_ref)
    drawn = 0
    for t in np.arange(0.0, script.duration_s, 0.37):
        sample = script.at(float(t))
        got = fast.render(sample.pose, sample.state)
        want = ref.render(sample.pose, sample.state)
        for a, b in zip(got, want, strict=True):
            np.testing.assert_array_equal(a, b)
        drawn += bool(want[2].any())
    assert drawn > 10  # the hand was in view, so the compositing ran
