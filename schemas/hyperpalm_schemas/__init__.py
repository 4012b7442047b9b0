"""HyperPalm's contract: message models, the key table and the codec. Imports no service."""

from hyperpalm_schemas import keys
from hyperpalm_schemas.base import Message
from hyperpalm_schemas.camera import CameraInfo, ColorFrame, DepthFrame
from hyperpalm_schemas.codec import DecodeError, decode, encode, peek_stamp, peek_type, restamp
from hyperpalm_schemas.control import BodyCommand, ControlMode, InputSource, ModePhase, ModeState
from hyperpalm_schemas.hand import (
    GESTURES,
    NUM_LANDMARKS,
    EnrolPrompt,
    Gesture,
    GestureLabel,
    HandLandmarks,
    HandPose,
)
from hyperpalm_schemas.header import SCHEMA_VERSION, Header, now_ns
from hyperpalm_schemas.health import Health, HealthStatus
from hyperpalm_schemas.params import ParamReply, ParamRequest
from hyperpalm_schemas.preview import CommandPreview, PreviewConfirm
from hyperpalm_schemas.robot import (
    JOINT_NAMES,
    JOINTS_PER_LEG,
    LEGS,
    BodyState,
    ClockReply,
    EStop,
    EStopReset,
    JointStates,
    JointTargets,
    SafetyLayer,
    SafetyState,
)

MESSAGE_TYPES: dict[str, type[Message]] = {
    t.__name__: t
    for t in (
        ColorFrame,
        DepthFrame,
        CameraInfo,
        HandLandmarks,
        Gesture,
        EnrolPrompt,
        HandPose,
        ModeState,
        BodyCommand,
        JointTargets,
        JointStates,
        BodyState,
        EStop,
        EStopReset,
        SafetyState,
        Health,
        ClockReply,
        ParamRequest,
        ParamReply,
        CommandPreview,
        PreviewConfirm,
    )
}

__all__ = [
    "GESTURES",
    "JOINTS_PER_LEG",
    "JOINT_NAMES",
    "LEGS",
    "MESSAGE_TYPES",
    "NUM_LANDMARKS",
    "SCHEMA_VERSION",
    "BodyCommand",
    "BodyState",
    "CameraInfo",
    "ClockReply",
    "ColorFrame",
    "CommandPreview",
    "ControlMode",
    "DecodeError",
    "DepthFrame",
    "EStop",
    "EStopReset",
    "EnrolPrompt",
    "Gesture",
    "GestureLabel",
    "HandLandmarks",
    "HandPose",
    "Header",
    "Health",
    "HealthStatus",
    "InputSource",
    "JointStates",
    "JointTargets",
    "Message",
    "ModePhase",
    "ModeState",
    "ParamReply",
    "ParamRequest",
    "PreviewConfirm",
    "SafetyLayer",
    "SafetyState",
    "decode",
    "encode",
    "keys",
    "now_ns",
    "peek_stamp",
    "peek_type",
    "restamp",
]
