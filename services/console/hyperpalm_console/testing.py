"""A scripted session: the messages one camera frame causes down the pipeline, for tests."""

from __future__ import annotations

import math

import cv2
import numpy as np

from hyperpalm_robot.kinematics import standing_angles
from hyperpalm_schemas import (
    BodyCommand,
    BodyState,
    ColorFrame,
    ControlMode,
    Gesture,
    GestureLabel,
    HandLandmarks,
    HandPose,
    Header,
    Health,
    HealthStatus,
    JointStates,
    JointTargets,
    Message,
    ModePhase,
    ModeState,
    SafetyLayer,
    SafetyState,
    keys,
)
from hyperpalm_schemas.keys import Topic

W, H = 640, 480
# An open palm in pixels: wrist, then thumb, index, middle, ring and little finger, 4 each.
_PALM = [(320, 400)] + [
    (320 + dx * k, 400 - dy * k)
    for dx, dy in ((-40, 25), (-14, 55), (0, 60), (14, 55), (30, 45))
    for k in (1, 2, 3, 4)
]
Stage = tuple[Topic[Message], Message, dict[str, str]]


def header(source: str, seq: int, stamp_ns: int, origin_ns: int = 0) -> Header:
    return Header(source=source, seq=seq, stamp_ns=stamp_ns, origin_stamp_ns=origin_ns)


def hand_image(i: int) -> np.ndarray:
    """A synthetic hand-camera picture: a gradient and a moving disc, never twice the same."""
    img = np.zeros((H, W, 3), np.uint8)
    img[:, :, 0] = np.linspace(40, 120, W, dtype=np.uint8)[None, :]
    img[:, :, 1] = np.linspace(30, 90, H, dtype=np.uint8)[:, None]
    cv2.circle(img, (320 + int(80 * math.sin(i / 10)), 240), 60, (60, 140, 230), -1)
    return img


def robot_jpeg(i: int) -> np.ndarray:
    img = np.full((240, 320, 3), (90, 70, 50), np.uint8)
    cv2.rectangle(img, (0, 160), (320, 240), (60, 110, 60), -1)  # floor
    cv2.rectangle(img, (140 + (i % 40), 100), (180 + (i % 40), 160), (30, 30, 200), -1)
    ok, buf = cv2.imencode(".jpg", img)
    assert ok
    return np.frombuffer(buf.tobytes(), np.uint8)


def frame_messages(i: int, t0_ns: int, period_ns: int = 50_000_000) -> list[Stage]:
    """Every stage's message for frame ``i``, stamped as if each stage took a few ms."""
    cap = t0_ns + i * period_ns
    ms = 1_000_000
    wiggle = math.sin(i / 8)
    pts = [(x + 10 * wiggle, float(y), 0.0) for x, y in _PALM]
    q = standing_angles()
    q[1::3] += 0.25 * wiggle  # thighs swing: the legs view moves
    return [
        (
            keys.COLOR,
            ColorFrame(
                header=header("camera", i, cap + 2 * ms, cap),
                camera="hand",
                encoding="bgr8",
                width=W,
                height=H,
                image=hand_image(i),
            ),
            {},
        ),
        (
            keys.ROBOT_CAMERA,
            ColorFrame(
                header=header("sim", i, cap + 9 * ms, cap),
                camera="front",
                encoding="jpeg",
                width=320,
                height=240,
                jpeg=robot_jpeg(i),
            ),
            {},
        ),
        (
            keys.LANDMARKS,
            HandLandmarks(
                header=header("gesture", i, cap + 21 * ms, cap),
                frame_seq=i,
                image_width=W,
                image_height=H,
                detected=True,
                points_px=pts,
                handedness="Right",
                score=0.97,
            ),
            {},
        ),
        (
            keys.GESTURE,
            Gesture(
                header=header("gesture", i, cap + 24 * ms, cap),
                frame_seq=i,
                label=GestureLabel.OPEN,
                raw_label=GestureLabel.OPEN,
                confidence=0.93,
                hand_present=True,
                probabilities={
                    GestureLabel.OPEN: 0.93,
                    GestureLabel.CLOSE: 0.04,
                    GestureLabel.ONE: 0.03,
                },
            ),
            {},
        ),
        (
            keys.HAND_POSE,
            HandPose(
                header=header("pose", i, cap + 30 * ms, cap),
                frame_seq=i,
                valid=True,
                position_m=(0.02, -0.01, 0.45),
                euler_deg=(5.0, -12.0, 30.0 * wiggle),
                quality=0.8,
            ),
            {},
        ),
        (
            keys.MODE_STATE,
            ModeState(
                header=header("modes", i, cap + 31 * ms, cap),
                mode=ControlMode.LINEAR,
                phase=ModePhase.ACTIVE,
                active=True,
                last_gesture=GestureLabel.OPEN,
                reason="Open after One",
                transitions=2,
            ),
            {},
        ),
        (
            keys.BODY_COMMAND,
            BodyCommand(
                header=header("modes", i, cap + 32 * ms, cap),
                ttl_ms=300,
                vx_mps=0.12,
                yaw_rate_rps=0.3 * wiggle,
                z_m=0.01,
            ),
            {},
        ),
        (
            keys.JOINT_TARGETS,
            JointTargets(
                header=header("gait", i, cap + 36 * ms, cap),
                positions_rad=list(q),
                commander="gait",
            ),
            {},
        ),
        (
            keys.JOINT_STATES,
            JointStates(
                header=header("servo_bridge", i, cap + 40 * ms, cap),
                positions_rad=list(q),
                velocities_rps=[0.0] * 12,
                efforts_nm=[0.0] * 12,
                torque_enabled=True,
            ),
            {},
        ),
        (
            keys.BODY_STATE,
            BodyState(
                header=header("servo_bridge", i, cap + 40 * ms),
                position_m=(0.01 * i, 0.0, 0.205),
                quaternion_wxyz=(1.0, 0.0, 0.0, 0.0),
                euler_deg=(0.0, 2.0, 0.0),
                velocity_mps=(0.12, 0.0, 0.0),
            ),
            {},
        ),
    ]


def health(service: str, stamp_ns: int, status: HealthStatus = HealthStatus.OK) -> Stage:
    msg = Health(
        header=header(service, 1, stamp_ns),
        service=service,
        status=status,
        tick_hz=30.0,
        ticks=100,
        cpu_s=1.5,
        rss_mb=80.0,
    )
    return keys.HEALTH, msg, {"service": service}


def safety(stamp_ns: int, estopped: bool = False, latch_id: str = "") -> Stage:
    msg = SafetyState(
        header=header("servo_bridge", 1, stamp_ns),
        estopped=estopped,
        torque_enabled=not estopped,
        layer=SafetyLayer.ESTOP if estopped else SafetyLayer.NONE,
        latch_id=latch_id,
    )
    return keys.SAFETY_STATE, msg, {}
