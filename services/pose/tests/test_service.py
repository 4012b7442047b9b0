import numpy as np
import pytest

from hyperpalm_pose.geometry import R_REF
from hyperpalm_pose.service import PoseService
from hyperpalm_pose.settings import PoseSettings
from hyperpalm_pose.sim.posed import PosedHand
from hyperpalm_pose.sim.render import D435
from hyperpalm_runtime import MemoryBus
from hyperpalm_schemas import CameraInfo, DepthFrame, HandLandmarks, Header, keys
from hyperpalm_schemas.rotations import axis_rotation

ROT = axis_rotation(0, np.radians(10)) @ R_REF
NEAR = PosedHand(ROT, np.array([0.0, 0.0, 0.50]))
FAR = PosedHand(ROT, np.array([0.0, 0.0, 0.70]))


def info(has_depth: bool = True) -> CameraInfo:
    k = D435
    return CameraInfo(
        header=Header.make("camera", 1), camera="color", driver="sim", width=k.width,
        height=k.height, fx=k.fx, fy=k.fy, cx=k.cx, cy=k.cy, has_depth=has_depth,
        depth_scale_m=0.001, fps=30.0,
    )  # fmt: skip


def depth_msg(seq: int, hand: PosedHand) -> DepthFrame:
    raw = np.round(hand.depth / 0.001).astype(np.uint16)
    return DepthFrame(
        header=Header.make("camera", seq, 1000 + seq), camera="color", frame_seq=seq,
        width=D435.width, height=D435.height, depth_scale_m=0.001, depth=raw,
    )  # fmt: skip


def landmarks_msg(seq: int, hand: PosedHand | None) -> HandLandmarks:
    common = dict(
        header=Header.make("gesture", seq, 1000 + seq), frame_seq=seq,
        image_width=D435.width, image_height=D435.height,
    )  # fmt: skip
    if hand is None:
        return HandLandmarks(**common, detected=False)
    pts = [(float(u), float(v), 0.0) for u, v in hand.uv]
    world = [tuple(float(c) for c in p) for p in hand.world]
    return HandLandmarks(**common, detected=True, points_px=pts, world_m=world, score=0.9)


@pytest.fixture
def rig() -> tuple[MemoryBus, PoseService]:
    bus = MemoryBus()
    return bus, PoseService(bus, PoseSettings(method="robust"))


def test_pairs_landmarks_with_the_same_frames_depth(rig: tuple[MemoryBus, PoseService]) -> None:
    bus, svc = rig
    bus.publish(keys.CAMERA_INFO, info())
    bus.publish(keys.DEPTH, depth_msg(5, NEAR))
    bus.publish(keys.DEPTH, depth_msg(6, FAR))
    bus.publish(keys.LANDMARKS, landmarks_msg(5, NEAR))
    svc.tick(0)
    (pose,) = bus.messages(keys.HAND_POSE)
    assert pose.valid and pose.has_depth and pose.frame_seq == 5
    assert abs(pose.position_m[2] - 0.50) < 0.01  # frame 5's depth, not the newer frame 6
    assert pose.header.origin_stamp_ns == 1005
    assert pose.quality > 0.5 and pose.method == "robust"


def test_landmarks_wait_for_their_depth(rig: tuple[MemoryBus, PoseService]) -> None:
    bus, svc = rig
    bus.publish(keys.CAMERA_INFO, info())
    bus.publish(keys.DEPTH, depth_msg(6, NEAR))
    bus.publish(keys.LANDMARKS, landmarks_msg(7, FAR))
    svc.tick(0)
    assert bus.messages(keys.HAND_POSE) == []  # depth 6 is not frame 7's
    bus.publish(keys.DEPTH, depth_msg(7, FAR))
    svc.tick(0)
    (pose,) = bus.messages(keys.HAND_POSE)
    assert pose.frame_seq == 7 and pose.has_depth and abs(pose.position_m[2] - 0.70) < 0.01


def test_lost_depth_frame_falls_back_without_mixing_frames(
    rig: tuple[MemoryBus, PoseService],
) -> None:
    bus, svc = rig
    bus.publish(keys.CAMERA_INFO, info())
    bus.publish(keys.LANDMARKS, landmarks_msg(8, NEAR))
    svc.tick(0)
    bus.publish(keys.DEPTH, depth_msg(9, FAR))  # frame 8's depth never came
    svc.tick(0)
    (pose,) = bus.messages(keys.HAND_POSE)
    assert pose.frame_seq == 8 and pose.valid and not pose.has_depth
    assert pose.quality <= 0.65 and "no depth" in pose.note  # never a depth frame's quality


def test_no_depth_camera_uses_the_fallback(rig: tuple[MemoryBus, PoseService]) -> None:
    bus, svc = rig
    bus.publish(keys.CAMERA_INFO, info(has_depth=False))
    bus.publish(keys.LANDMARKS, landmarks_msg(3, NEAR))
    svc.tick(0)
    (pose,) = bus.messages(keys.HAND_POSE)
    assert pose.valid and not pose.has_depth
    assert pose.quality <= 0.65 and "no depth" in pose.note
    assert abs(pose.position_m[2] - 0.5) < 0.05
    assert svc.health()[0].value == "degraded"


def test_no_hand_publishes_invalid_pose(rig: tuple[MemoryBus, PoseService]) -> None:
    bus, svc = rig
    bus.publish(keys.CAMERA_INFO, info())
    bus.publish(keys.LANDMARKS, landmarks_msg(4, None))
    svc.tick(0)
    (pose,) = bus.messages(keys.HAND_POSE)
    assert not pose.valid and pose.frame_seq == 4 and pose.header.origin_stamp_ns == 1004


def test_no_camera_info_yet_means_no_pose(rig: tuple[MemoryBus, PoseService]) -> None:
    bus, svc = rig
    bus.publish(keys.LANDMARKS, landmarks_msg(1, NEAR))
    svc.tick(0)
    (pose,) = bus.messages(keys.HAND_POSE)
    assert not pose.valid
    assert svc.health()[0].value == "degraded"


def test_depth_buffer_is_bounded(rig: tuple[MemoryBus, PoseService]) -> None:
    bus, svc = rig
    bus.publish(keys.CAMERA_INFO, info())
    for seq in range(20):
        bus.publish(keys.DEPTH, depth_msg(seq, NEAR))
    svc.tick(0)
    assert sorted(svc.depth) == list(range(20 - svc.settings.depth_buffer, 20))
