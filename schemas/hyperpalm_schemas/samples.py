"""One valid example of every message type, for contract tests, tools and fakes."""

from __future__ import annotations

import numpy as np

from hyperpalm_schemas.base import Message
from hyperpalm_schemas.camera import CameraInfo, ColorFrame, DepthFrame
from hyperpalm_schemas.control import BodyCommand, ControlMode, ModePhase, ModeState
from hyperpalm_schemas.hand import EnrolPrompt, Gesture, GestureLabel, HandLandmarks, HandPose
from hyperpalm_schemas.header import Header
from hyperpalm_schemas.health import Health, HealthStatus
from hyperpalm_schemas.keys import TOPICS, Topic
from hyperpalm_schemas.params import ParamReply, ParamRequest
from hyperpalm_schemas.preview import CommandPreview, PreviewConfirm
from hyperpalm_schemas.robot import (
    BodyState,
    ClockReply,
    EStop,
    EStopReset,
    JointStates,
    JointTargets,
    SafetyLayer,
    SafetyState,
)


def _header(seq: int = 1) -> Header:
    return Header(
        source="sample",
        seq=seq,
        stamp_ns=1_700_000_000_000_000_000 + seq,
        origin_stamp_ns=1_700_000_000_000_000_000,
    )


def examples(seq: int = 1) -> list[Message]:
    """A valid instance of every message type; arrays hold a deterministic pattern."""
    h = _header(seq)
    rng = np.random.default_rng(seq)
    image = rng.integers(0, 256, size=(48, 64, 3), dtype=np.uint8)
    depth = rng.integers(0, 4000, size=(48, 64), dtype=np.uint16)
    points = [(100.0 + i, 200.0 - i, -0.01 * i) for i in range(21)]
    world = [(0.001 * i, -0.002 * i, 0.0005 * i) for i in range(21)]
    q12 = [0.0, 0.7, -1.4] * 4
    return [
        ColorFrame(header=h, camera="demo", encoding="bgr8", width=64, height=48, image=image),
        ColorFrame(
            header=h,
            camera="robot",
            encoding="jpeg",
            width=64,
            height=48,
            jpeg=np.frombuffer(b"\xff\xd8\xff\xe0fakejpeg\xff\xd9", dtype=np.uint8).copy(),
        ),
        DepthFrame(
            header=h,
            camera="demo",
            frame_seq=seq,
            width=64,
            height=48,
            depth_scale_m=0.001,
            depth=depth,
        ),
        CameraInfo(
            header=h,
            camera="demo",
            driver="demo",
            width=640,
            height=480,
            fx=615.0,
            fy=615.0,
            cx=320.0,
            cy=240.0,
            has_depth=True,
            depth_scale_m=0.001,
            fps=30.0,
        ),
        HandLandmarks(
            header=h,
            frame_seq=seq,
            image_width=640,
            image_height=480,
            detected=True,
            points_px=points,
            world_m=world,
            handedness="Right",
            score=0.97,
            processing_ms=12.5,
        ),
        HandLandmarks(header=h, frame_seq=seq, image_width=640, image_height=480, detected=False),
        Gesture(
            header=h,
            frame_seq=seq,
            label=GestureLabel.OPEN,
            raw_label=GestureLabel.OPEN,
            confidence=0.98,
            probabilities={GestureLabel.OPEN: 0.98, GestureLabel.ONE: 0.02},
            hand_present=True,
            processing_ms=0.2,
        ),
        EnrolPrompt(
            header=h,
            profile="alice",
            step=2,
            steps=7,
            label=GestureLabel.THREE,
            instruction="Index, middle and ring finger up",
            state="recording",
            progress=0.4,
            samples=120,
        ),
        HandPose(
            header=h,
            frame_seq=seq,
            valid=True,
            position_m=(0.01, -0.02, 0.55),
            quaternion_wxyz=(1.0, 0.0, 0.0, 0.0),
            euler_deg=(1.0, -2.0, 3.0),
            quality=0.9,
            has_depth=True,
            method="robust",
            processing_ms=0.8,
        ),
        ModeState(
            header=h,
            mode=ControlMode.LINEAR,
            phase=ModePhase.ACTIVE,
            active=True,
            last_gesture=GestureLabel.OPEN,
            reason="Open while armed",
            transitions=2,
        ),
        CommandPreview(
            header=h,
            preview=True,
            holding=True,
            engagement=3,
            still_s=0.2,
            vx_mps=0.1,
            yaw_rate_rps=0.2,
            pose=(0.0, 0.0, -0.02, 0.05, 0.0, 0.0),
            dt_s=0.05,
            positions_m=[(0.005 * i, 0.0, 0.19) for i in range(21)],
            rpy_rad=[(0.05, 0.0, 0.01 * i) for i in range(21)],
            joints_end_rad=q12,
        ),
        PreviewConfirm(header=h, confirm=True, engagement=3),
        BodyCommand(header=h, ttl_ms=200, vx_mps=0.1, yaw_rate_rps=0.2, z_m=0.01, roll_rad=0.05),
        JointTargets(header=h, positions_rad=q12, commander="gait-1"),
        JointStates(
            header=h,
            positions_rad=q12,
            velocities_rps=[0.0] * 12,
            efforts_nm=[0.1] * 12,
            torque_enabled=True,
        ),
        BodyState(
            header=h,
            position_m=(0.0, 0.0, 0.2),
            quaternion_wxyz=(1.0, 0.0, 0.0, 0.0),
            euler_deg=(0.0, 0.0, 0.0),
        ),
        EStop(header=h, reason="button"),
        EStopReset(header=h, reason="operator", confirm=True, latch_id="3f2a9c"),
        SafetyState(header=h, estopped=False, torque_enabled=True, layer=SafetyLayer.NONE),
        ClockReply(header=h),
        ParamRequest(header=h, name="vx_gain", value_json="2.0"),
        ParamReply(
            header=h, service="modes", ok=True, values_json={"vx_gain": "2.0"}, live=("vx_gain",)
        ),
        Health(header=h, service="sample", status=HealthStatus.OK, tick_hz=30.0, ticks=10),
    ]


def topic_examples() -> list[tuple[Topic[Message], Message]]:
    """Each example sent on a topic, with its topic (query replies such as ClockReply have none)."""
    by_type = {t.message: t for t in TOPICS}
    return [(by_type[type(m)], m) for m in examples() if type(m) in by_type]


def same(a: Message, b: Message) -> bool:
    """Field-by-field equality that compares numpy arrays by value, dtype and shape."""
    if type(a) is not type(b):
        return False
    for name in type(a).model_fields:
        x, y = getattr(a, name), getattr(b, name)
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            if not (
                isinstance(x, np.ndarray)
                and isinstance(y, np.ndarray)
                and x.dtype == y.dtype
                and np.array_equal(x, y)
            ):
                return False
        elif x != y:
            return False
    return True
