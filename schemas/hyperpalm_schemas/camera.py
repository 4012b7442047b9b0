"""Camera messages: colour and depth frames, and the intrinsics that go with them."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, StrictBool, model_validator

from hyperpalm_schemas.arrays import Uint8Bytes, Uint8Image, Uint16Image
from hyperpalm_schemas.base import Message
from hyperpalm_schemas.control import InputSource


class ColorFrame(Message):
    """A colour image: raw BGR pixels, or a JPEG (the robot's camera link)."""

    camera: str = Field(min_length=1, max_length=64)
    encoding: Literal["bgr8", "jpeg"]
    width: int = Field(gt=0, le=8192)
    height: int = Field(gt=0, le=8192)
    image: Uint8Image | None = None
    jpeg: Uint8Bytes | None = None

    @model_validator(mode="after")
    def _payload_matches(self) -> ColorFrame:
        if self.encoding == "bgr8":
            if self.image is None or self.jpeg is not None:
                raise ValueError("bgr8 frames carry image only")
            if self.image.shape != (self.height, self.width, 3):
                raise ValueError(
                    f"image shape {self.image.shape} != ({self.height}, {self.width}, 3)"
                )
        elif self.jpeg is None or self.image is not None:
            raise ValueError("jpeg frames carry jpeg only")
        return self


class DepthFrame(Message):
    """Depth aligned to the colour frame with the same sequence number; 0 means no data."""

    camera: str = Field(min_length=1, max_length=64)
    frame_seq: int = Field(ge=0, description="seq of the colour frame this depth is aligned to")
    width: int = Field(gt=0, le=8192)
    height: int = Field(gt=0, le=8192)
    depth_scale_m: float = Field(gt=0.0, le=0.1, description="metres per depth unit")
    depth: Uint16Image

    @model_validator(mode="after")
    def _shape_matches(self) -> DepthFrame:
        if self.depth.shape != (self.height, self.width):
            raise ValueError(f"depth shape {self.depth.shape} != ({self.height}, {self.width})")
        return self

    def metres(self) -> np.ndarray:
        """Depth in metres as float32 (a new array)."""
        return self.depth.astype(np.float32) * np.float32(self.depth_scale_m)


class CameraInfo(Message):
    """Pinhole intrinsics of the colour stream, and the depth scale if there is depth."""

    camera: str = Field(min_length=1, max_length=64)
    driver: str = Field(min_length=1, max_length=64)
    width: int = Field(gt=0, le=8192)
    height: int = Field(gt=0, le=8192)
    fx: float = Field(gt=0.0)
    fy: float = Field(gt=0.0)
    cx: float
    cy: float
    has_depth: StrictBool
    depth_scale_m: float = Field(default=0.001, gt=0.0, le=0.1)
    fps: float = Field(gt=0.0, le=1000.0)
    input_source: InputSource = Field(
        default=InputSource.UNKNOWN,
        description="live (a camera on a real hand) or synthetic (demo, playback)",
    )
