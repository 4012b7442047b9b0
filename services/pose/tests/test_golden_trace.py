"""The pose service's hand poses over a moving, turning simulated hand (depth with noise and
holes) equal the trace recorded before its hot paths were rewritten, to 1e-9.

Rewrite the trace (only on purpose, from the code whose outputs are the reference):
    python services/pose/tests/test_golden_trace.py --write
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from hyperpalm_pose.geometry import R_REF
from hyperpalm_pose.service import PoseService
from hyperpalm_pose.settings import PoseSettings
from hyperpalm_pose.sim.posed import PosedHand
from hyperpalm_pose.sim.render import D435
from hyperpalm_runtime import MemoryBus
from hyperpalm_schemas import CameraInfo, DepthFrame, HandLandmarks, HandPose, Header, keys
from hyperpalm_schemas.rotations import axis_rotation

TRACE = Path(__file__).with_name("data") / "pose_golden_trace.npz"
FRAMES = 60


def hand(i: int) -> PosedHand:
    rot = axis_rotation(0, np.radians(10 + 0.5 * i)) @ axis_rotation(1, np.radians(i % 20 - 10))
    return PosedHand(rot @ R_REF, np.array([0.002 * i - 0.05, 0.01, 0.45 + 0.004 * i]))


def run() -> np.ndarray:
    """One row per frame: valid, has_depth, position, quaternion, euler, quality."""
    bus = MemoryBus(max_future_ms=0)
    svc = PoseService(bus, PoseSettings(method="robust"))
    k = D435
    bus.publish(
        keys.CAMERA_INFO,
        CameraInfo(
            header=Header(source="camera", seq=1, stamp_ns=1), camera="color", driver="sim",
            width=k.width, height=k.height, fx=k.fx, fy=k.fy, cx=k.cx, cy=k.cy,
            has_depth=True, depth_scale_m=0.001, fps=30.0,
        ),
    )  # fmt: skip
    rng = np.random.default_rng(3)
    for i in range(FRAMES):
        h, seq, stamp = hand(i), i + 1, 1_000_000_000 + i * 33_333_333
        z = h.depth + rng.normal(0, 0.002, h.depth.shape)
        z[rng.random(z.shape) < 0.05] = 0.0  # holes
        raw = np.round(np.clip(z, 0, 60) / 0.001).astype(np.uint16)
        bus.publish(
            keys.DEPTH,
            DepthFrame(
                header=Header(source="camera", seq=2 * seq, stamp_ns=stamp), camera="color",
                frame_seq=seq, width=k.width, height=k.height, depth_scale_m=0.001,
                depth=raw,
            ),
            camera="color",
        )  # fmt: skip
        bus.publish(
            keys.LANDMARKS,
            HandLandmarks(
                header=Header(source="gesture", seq=seq, stamp_ns=stamp, origin_stamp_ns=stamp),
                frame_seq=seq, image_width=k.width, image_height=k.height, detected=True,
                points_px=[(float(u) + rng.normal(0, 0.5), float(v), 0.0) for u, v in h.uv],
                world_m=[(float(a), float(b), float(c)) for a, b, c in h.world], score=0.9,
            ),
        )  # fmt: skip
        svc.tick(stamp + 5_000_000)
    rows = []
    for p in bus.messages(keys.HAND_POSE):
        assert isinstance(p, HandPose)
        flags = [float(p.valid), float(p.has_depth)]
        rows.append([*flags, *p.position_m, *p.quaternion_wxyz, *p.euler_deg, p.quality])
    return np.array(rows)


def test_poses_match_the_recorded_trace() -> None:
    expected = np.load(TRACE)["poses"]
    got = run()
    assert got.shape == expected.shape
    np.testing.assert_allclose(got, expected, atol=1e-9, rtol=0)
    assert expected[:, 0].sum() > 0.8 * FRAMES and expected[:, 1].sum() > 0.8 * FRAMES


if __name__ == "__main__" and "--write" in sys.argv:
    TRACE.parent.mkdir(exist_ok=True)
    np.savez_compressed(TRACE, poses=run())
    print(f"wrote {TRACE}")
