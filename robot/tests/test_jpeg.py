"""The robot side's JPEG encoder: camera frames are BGR, MuJoCo renders are RGB."""

from __future__ import annotations

import io

import numpy as np
from PIL import Image

from hyperpalm_robot.jpeg import encode_jpeg


def decoded_rgb(jpeg: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(jpeg)).convert("RGB"))


def test_bgr_and_rgb_frames_decode_to_the_same_colour() -> None:
    bgr = np.zeros((48, 64, 3), np.uint8)
    bgr[..., 2] = 230  # red in BGR
    rgb = np.ascontiguousarray(bgr[..., ::-1])
    for image in (decoded_rgb(encode_jpeg(bgr)), decoded_rgb(encode_jpeg(rgb, channels="rgb"))):
        assert image.shape == (48, 64, 3)
        r, g, b = image[24, 32].astype(int)
        assert r > 200 and g < 30 and b < 30


def test_quality_trades_size() -> None:
    rng = np.random.default_rng(0)
    noise = rng.integers(0, 255, (120, 160, 3), dtype=np.uint8)
    assert len(encode_jpeg(noise, 30)) < len(encode_jpeg(noise, 95))
