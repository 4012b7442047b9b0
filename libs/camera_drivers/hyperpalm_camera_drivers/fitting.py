"""A source image fitted into the stream's size: aspect kept, letterboxed, intrinsics moved."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hyperpalm_schemas.camera_model import Intrinsics


@dataclass(frozen=True)
class Fit:
    """How a ``source`` (w, h) image lands in the stream's frame: resized to ``size`` (the same
    scale on both axes, up to rounding) and placed at (left, top)."""

    source: tuple[int, int]
    size: tuple[int, int]
    left: int
    top: int

    @property
    def identity(self) -> bool:
        return self.source == self.size and self.left == self.top == 0

    def intrinsics(
        self,
        source: tuple[float, float, float, float],
        width: int,
        height: int,
        has_depth: bool,
        depth_scale_m: float,
    ) -> Intrinsics:
        """The stream's intrinsics from the source's (fx, fy, cx, cy) in source pixels."""
        fx, fy, cx, cy = source
        sx, sy = self.size[0] / self.source[0], self.size[1] / self.source[1]
        return Intrinsics(
            width,
            height,
            fx * sx,
            fy * sy,
            (cx + 0.5) * sx - 0.5 + self.left,  # pixel centres, as cv2.resize maps them
            (cy + 0.5) * sy - 0.5 + self.top,
            has_depth,
            depth_scale_m,
        )


def fit_of(source_w: int, source_h: int, width: int, height: int) -> Fit:
    """The aspect-keeping fit of a source into width x height, centred."""
    scale = min(width / source_w, height / source_h)
    new_w = min(width, max(1, round(source_w * scale)))
    new_h = min(height, max(1, round(source_h * scale)))
    return Fit((source_w, source_h), (new_w, new_h), (width - new_w) // 2, (height - new_h) // 2)


def _letterbox(
    image: np.ndarray, width: int, height: int, interpolation: int, border: int
) -> np.ndarray:
    """Scale to fit inside width x height keeping the aspect ratio, centred, bordered.

    Stretching would make the pixels non-square: the intrinsics (square pixels, centred
    principal point) would no longer hold, and a hand's proportions, which the gesture
    features measure, would change with the source's shape.
    """
    import cv2

    h, w = image.shape[:2]
    fit = fit_of(w, h, width, height)
    if fit.identity:
        return image
    new_w, new_h = fit.size
    resized = cv2.resize(image, (new_w, new_h), interpolation=interpolation)
    return cv2.copyMakeBorder(
        resized,
        fit.top,
        height - new_h - fit.top,
        fit.left,
        width - new_w - fit.left,
        border,
        value=0,
    )


def fit_color(image: np.ndarray, width: int, height: int) -> np.ndarray:
    """A BGR image at the configured size: scaled to fit with its aspect ratio kept, the rest
    filled by repeating the edge (which also gives a hand that filled a photo some context for
    the palm detector). A no-op when it already fits."""
    import cv2

    if image.ndim == 2:
        image = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    elif image.shape[2] == 4:
        image = cv2.cvtColor(image, cv2.COLOR_BGRA2BGR)
    h, w = image.shape[:2]
    interpolation = cv2.INTER_AREA if w > width or h > height else cv2.INTER_CUBIC
    fitted = _letterbox(image, width, height, interpolation, cv2.BORDER_REPLICATE)
    return np.ascontiguousarray(fitted)


def fit_depth(depth: np.ndarray, width: int, height: int) -> np.ndarray:
    """Depth fitted exactly as ``fit_color`` fits its colour image, with nearest neighbour so no
    invented depths appear at edges; the border is 0 (no depth)."""
    import cv2

    fitted = _letterbox(depth, width, height, cv2.INTER_NEAREST, cv2.BORDER_CONSTANT)
    return np.ascontiguousarray(fitted, dtype=np.uint16)
