"""Renders the demo session: a real hand photo placed in a synthetic room, with matching depth.

The photo (a crop around the hand) is scaled so the hand has its real size at the scripted
distance, turned and foreshortened by the scripted angles, and blended onto the background.
Depth is the wall plane behind, and the hand's own tilted plane over the hand mask.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from hyperpalm_camera.demo_script import ASSETS, HandState
from hyperpalm_schemas.camera_model import Intrinsics
from hyperpalm_schemas.rotations import axis_rotation, planar_rotation

CROP_MARGIN = 0.45  # must match tools/make_demo_assets.py: crop side / hand box = 1 + 2 * margin
DEPTH_NOISE_AT_1M = 0.002  # metres of depth noise at 1 m; stereo noise grows with z squared


@dataclass(frozen=True)
class HandPhoto:
    """A hand crop, its hand mask, and the blend weight that fades the crop's edges out."""

    name: str
    image: np.ndarray
    mask: np.ndarray
    alpha: np.ndarray

    @property
    def hand_px(self) -> float:
        """Side of the hand box in photo pixels."""
        return self.image.shape[1] / (1 + 2 * CROP_MARGIN)


def feather(size: int, border: float = 0.22) -> np.ndarray:
    """A square weight: 1 in the middle, falling smoothly to 0 over the outer ``border``."""
    r = np.linspace(-1.0, 1.0, size, dtype=np.float32)
    edge = np.clip((1.0 - np.abs(r)) / border, 0.0, 1.0)
    edge = edge * edge * (3 - 2 * edge)
    return np.outer(edge, edge)


def load_photos(folder: Path = ASSETS) -> dict[str, HandPhoto]:
    """Every ``<name>.jpg`` with a ``<name>_mask.png`` beside it."""
    photos = {}
    for path in sorted(folder.glob("*.jpg")):
        mask = cv2.imread(str(path.with_name(path.stem + "_mask.png")), cv2.IMREAD_GRAYSCALE)
        image = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if mask is None or image is None:
            continue
        alpha = np.maximum(feather(image.shape[0]), (mask > 127).astype(np.float32))
        photos[path.stem] = HandPhoto(path.stem, image, mask, alpha)
    return photos


def wall_colour(photos: dict[str, HandPhoto]) -> np.ndarray:
    """The median colour along the photos' edges, so the crops blend into the wall."""
    edges = [
        np.concatenate([p.image[:8].reshape(-1, 3), p.image[:, :8].reshape(-1, 3)])
        for p in photos.values()
    ]
    if not edges:
        return np.array([178, 192, 200], np.float32)
    return np.median(np.concatenate(edges), axis=0).astype(np.float32)


def room(
    intr: Intrinsics, wall_m: float, wall: np.ndarray, seed: int = 7
) -> tuple[np.ndarray, np.ndarray]:
    """A plain wall, lit from one side, with a door frame: colour (bgr8) and depth (metres)."""
    h, w = intr.height, intr.width
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    light = 0.9 + 0.18 * np.exp(-(((xx - 0.3 * w) / w) ** 2 + ((yy - 0.2 * h) / h) ** 2) * 2.0)
    texture = cv2.GaussianBlur(rng.normal(0, 6, (h, w)).astype(np.float32), (0, 0), 1.2)
    color = light[..., None] * wall + texture[..., None]
    door = (slice(int(0.08 * h), h), slice(int(0.78 * w), int(0.95 * w)))
    color[door] = color[door] * 0.55 + np.array([60, 90, 120], np.float32) * 0.45
    # The wall turns a few degrees away from the camera, left to right.
    x = (xx - intr.cx) / intr.fx
    depth = wall_m / (1.0 - x * math.tan(math.radians(8.0)))
    depth[door] += 0.03
    return np.clip(color, 0, 255).astype(np.uint8), depth.astype(np.float32)


class DemoRenderer:
    """Draws one frame of the demo session at the camera's resolution and intrinsics."""

    def __init__(
        self,
        intr: Intrinsics,
        photos: dict[str, HandPhoto],
        hand_span_m: float = 0.18,
        wall_m: float = 1.6,
    ) -> None:
        self.intr = intr
        self.photos = photos
        self.hand_span_m = hand_span_m
        self.background, wall_depth = room(intr, wall_m, wall_colour(photos))
        rng = np.random.default_rng(11)
        # A few noisy copies of the wall's depth, cycled, so a frame costs no random numbers.
        self._noise = rng.standard_normal((4, intr.height, intr.width)).astype(np.float32)
        self._walls = [self._to_units(wall_depth, n) for n in self._noise]
        self.frame = 0

    def _to_units(self, depth_m: np.ndarray, noise: np.ndarray) -> np.ndarray:
        # depth + noise * (k * depth * depth), then to sensor units, in one buffer
        noisy = depth_m * DEPTH_NOISE_AT_1M
        noisy *= depth_m
        noisy *= noise
        noisy += depth_m
        noisy /= self.intr.depth_scale_m
        return np.clip(noisy, 0, 65535, out=noisy).astype(np.uint16)

    def transform(self, photo: HandPhoto, s: HandState) -> np.ndarray:
        """2x3 affine from photo pixels to frame pixels."""
        i = self.intr
        u, v = i.cx + i.fx * s.x_m / s.z_m, i.cy + i.fy * s.y_m / s.z_m
        scale = i.fx * self.hand_span_m / s.z_m / photo.hand_px
        sx = scale * math.cos(math.radians(s.yaw_deg))
        sy = scale * math.cos(math.radians(s.pitch_deg))
        half = photo.image.shape[1] / 2
        a = planar_rotation(math.radians(s.roll_deg)) @ np.diag([sx, sy])
        t = np.array([u, v]) - a @ np.array([half, half])
        return np.hstack([a, t[:, None]])

    def render(self, pose: str, s: HandState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Colour (H,W,3 uint8), depth (H,W uint16, sensor units) and the hand mask (H,W bool)."""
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
        if x1 > x0 and y1 > y0:  # the hand is at least partly in view: draw only its box
            roi = m.copy()
            roi[:, 2] -= (x0, y0)
            size = (x1 - x0, y1 - y0)
            img = cv2.warpAffine(photo.image, roi, size, flags=cv2.INTER_LINEAR)
            alpha = cv2.warpAffine(photo.alpha, roi, size, flags=cv2.INTER_LINEAR)[..., None]
            hand = cv2.warpAffine(photo.mask, roi, size, flags=cv2.INTER_NEAREST) > 127
            box = (slice(y0, y1), slice(x0, x1))
            back = color[box].astype(np.float32)
            # back + alpha * (img - back), in place: the same float32 operations, no temporaries
            blend = img.astype(np.float32)
            blend -= back
            blend *= alpha
            blend += back
            color[box] = blend.astype(np.uint8)
            plane = self._to_units(self._hand_plane(s, x0, y0, x1, y1), self._noise[k][box])
            np.copyto(depth[box], plane, where=hand)
            mask[box] = hand
        return color, depth, mask

    def _hand_plane(self, s: HandState, x0: int, y0: int, x1: int, y1: int) -> np.ndarray:
        """Depth along each pixel's ray to the plane of the palm, tilted by yaw and pitch."""
        i = self.intr
        yaw, pitch = math.radians(s.yaw_deg), math.radians(s.pitch_deg)
        # Palm normal, pointing at the camera, turned by yaw (about y) then pitch (about x).
        n = axis_rotation(0, pitch) @ axis_rotation(1, yaw) @ np.array([0.0, 0.0, -1.0])
        p0 = np.array([s.x_m, s.y_m, s.z_m])
        xs = (np.arange(x0, x1, dtype=np.float32) - i.cx) / i.fx
        ys = (np.arange(y0, y1, dtype=np.float32) - i.cy) / i.fy
        denom = np.add.outer(n[1] * ys, n[0] * xs)  # float64, as numpy's scalars make it
        denom += n[2]
        return np.divide(float(n @ p0), denom, out=denom).astype(np.float32)
