"""The robot side's JPEG encoder, for the robot's view real or simulated (the robot camera
service, the simulator's camera): Pillow, so the robot needs no OpenCV for it.

The operator's console keeps its own OpenCV encoder (``hyperpalm_console.video``): it already
has OpenCV, and there OpenCV is about twice as fast (6.8 ms against 13 ms for a 640x480 frame
at quality 70 on the 2-core CI machine under load).
"""

from __future__ import annotations

import io
from typing import Literal

import numpy as np
from PIL import Image


def encode_jpeg(
    image: np.ndarray, quality: int = 80, *, channels: Literal["bgr", "rgb"] = "bgr"
) -> bytes:
    """JPEG bytes of a colour image: BGR camera frames by default; MuJoCo renders RGB."""
    rgb = image[..., ::-1] if channels == "bgr" else image
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(rgb, dtype=np.uint8), "RGB").save(
        buf, format="JPEG", quality=quality
    )
    return buf.getvalue()
