"""The depth codec gives back every payload byte for byte, and is smaller than zstd alone on
depth that looks like a sensor's (smooth surfaces, noise)."""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np
import pytest
import zstandard

from hyperpalm_schemas import DepthFrame, Header, encode
from hyperpalm_tools.depth_codec import DepthCodecError, pack, unpack

Z = zstandard.ZstdCompressor(level=3)
U = zstandard.ZstdDecompressor()


def _payload(depth: np.ndarray) -> bytes:
    h, w = depth.shape
    header = Header(source="camera", seq=3, stamp_ns=10, origin_stamp_ns=10)
    return encode(
        DepthFrame(header=header, camera="demo", frame_seq=3, width=w, height=h,
                   depth_scale_m=0.001, depth=depth)
    )  # fmt: skip


def _sensor_like(seed: int) -> np.ndarray:
    """A tilted wall at ~1.6 m with 5 mm noise and a nearer box, in mm (the demo's model)."""
    rng = np.random.default_rng(seed)
    _yy, xx = np.mgrid[0:480, 0:640]
    depth = 1600 + 0.3 * xx + rng.normal(0, 5, (480, 640))
    depth[100:300, 200:400] = 500 + rng.normal(0, 1, (200, 200))
    depth[rng.random((480, 640)) < 0.02] = 0  # holes
    return depth.astype(np.uint16)


@pytest.mark.parametrize(
    "depth",
    [
        np.random.default_rng(0).integers(0, 65536, (480, 640), dtype=np.uint16),
        np.array([[0, 65535, 0], [65535, 0, 65535]], dtype=np.uint16),
        np.zeros((1, 1), np.uint16),
        np.full((7, 3), 65535, np.uint16),
        _sensor_like(1),
    ],
    ids=["random", "extremes", "one-pixel", "saturated", "sensor-like"],
)
def test_round_trip_is_exact(depth: np.ndarray) -> None:
    payload = _payload(depth)
    h, w = depth.shape
    assert unpack(pack(payload, h, w, Z), U) == payload


def test_smaller_than_zstd_on_sensor_like_depth() -> None:
    payload = _payload(_sensor_like(2))
    packed = pack(payload, 480, 640, Z)
    print(f"sensor-like 640x480: zstd {len(Z.compress(payload))} B, packed {len(packed)} B")
    assert len(packed) < 0.75 * len(Z.compress(payload))


SR305 = Path(os.environ.get("HYPERPALM_DATA", "/nonexistent")) / "depth" / "sr305"


@pytest.mark.skipif(
    not SR305.is_dir(), reason=f"needs the SR305 frames of HYPERPALM_DATA ({SR305})"
)
def test_real_sensor_frames_round_trip_and_shrink() -> None:
    paths = sorted(SR305.glob("*/*.png"))
    assert paths, f"no frames in {SR305}"
    for path in paths:
        depth = np.asarray(cv2.imread(str(path), cv2.IMREAD_UNCHANGED), dtype=np.uint16)
        h, w = depth.shape
        payload = _payload(depth)
        packed = pack(payload, h, w, Z)
        assert unpack(packed, U) == payload
        assert len(packed) < 0.75 * len(Z.compress(payload))


def test_refuses_what_it_did_not_pack() -> None:
    with pytest.raises(DepthCodecError):
        unpack(b"not a depth frame", U)
    with pytest.raises(DepthCodecError):
        pack(b"short", 480, 640, Z)
