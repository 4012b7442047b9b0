"""The key table: every Zenoh key expression, declared once, paired with its message type.

Keys live under ``hyperpalm/<robot>/``. A topic is a *stream* (latest value wins: frames,
landmarks, commands) or an *event* (every message matters: e-stop, mode changes).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Generic, Literal, TypeVar

from hyperpalm_schemas.base import Message
from hyperpalm_schemas.camera import CameraInfo, ColorFrame, DepthFrame
from hyperpalm_schemas.control import BodyCommand, ModeState
from hyperpalm_schemas.hand import EnrolPrompt, Gesture, HandLandmarks, HandPose
from hyperpalm_schemas.health import Health
from hyperpalm_schemas.params import ParamReply, ParamRequest
from hyperpalm_schemas.preview import CommandPreview, PreviewConfirm
from hyperpalm_schemas.robot import (
    BodyState,
    ClockReply,
    EStop,
    EStopReset,
    JointStates,
    JointTargets,
    SafetyState,
)

M = TypeVar("M", bound=Message, covariant=True)
"""Covariant: a topic of one message type is a topic of messages (Topic is immutable)."""
ROOT = "hyperpalm"
_CHUNK = re.compile(r"^[A-Za-z0-9_\-.]+$")
_PARAM = re.compile(r"\{(\w+)\}")


def check_chunk(value: str) -> str:
    """A single key chunk (robot id, service name): no '/', '*', '$', '?' or '#'."""
    if not _CHUNK.match(value):
        raise ValueError(f"{value!r} is not a valid key chunk")
    return value


@dataclass(frozen=True)
class Topic(Generic[M]):
    """A key template and the one message type that may be sent on it.

    ``kind`` sets how Zenoh delivers it (``hyperpalm_runtime.zenoh_bus``): a ``stream`` is
    dropped under congestion, as a newer value follows; an ``event`` (e-stop, reset, confirm,
    safety and mode state) goes at high priority and is never dropped: its sender waits.
    """

    name: str
    message: type[M]
    kind: Literal["stream", "event"]
    side: Literal["operator", "robot"]
    description: str

    def key(self, robot: str, **params: str) -> str:
        """The concrete key for ``robot``; templates such as ``health/{service}`` need params."""
        check_chunk(robot)
        name = self.name
        for p in _PARAM.findall(self.name):
            name = name.replace("{" + p + "}", check_chunk(params[p]))
        return f"{ROOT}/{robot}/{name}"

    def pattern(self, robot: str) -> str:
        """A key expression matching every instance of the template."""
        return f"{ROOT}/{check_chunk(robot)}/{_PARAM.sub('*', self.name)}"

    @property
    def params(self) -> tuple[str, ...]:
        return tuple(_PARAM.findall(self.name))


COLOR = Topic("camera/color", ColorFrame, "stream", "operator", "hand camera colour frames (BGR)")
DEPTH = Topic("camera/depth", DepthFrame, "stream", "operator", "depth aligned to colour")
CAMERA_INFO = Topic("camera/info", CameraInfo, "stream", "operator", "intrinsics, depth scale")
LANDMARKS = Topic("hand/landmarks", HandLandmarks, "stream", "operator", "21 MediaPipe landmarks")
GESTURE = Topic("hand/gesture", Gesture, "stream", "operator", "gesture label, probabilities")
ENROL = Topic("hand/enrol", EnrolPrompt, "event", "operator", "enrolment prompt, progress")
HAND_POSE = Topic("hand/pose", HandPose, "stream", "operator", "6D hand pose, camera frame")
MODE_STATE = Topic("modes/state", ModeState, "event", "operator", "mode state machine")
PREVIEW = Topic("modes/preview", CommandPreview, "stream", "operator", "predicted body path")
PREVIEW_CONFIRM = Topic(
    "modes/preview/confirm", PreviewConfirm, "event", "operator", "release a previewed command"
)
BODY_COMMAND = Topic("cmd/body", BodyCommand, "stream", "operator", "body velocity/pose, with TTL")
JOINT_TARGETS = Topic("robot/joint_targets", JointTargets, "stream", "robot", "12 joint targets")
JOINT_STATES = Topic("robot/joint_states", JointStates, "stream", "robot", "measured joints")
BODY_STATE = Topic("robot/body_state", BodyState, "stream", "robot", "measured body pose")
ROBOT_CAMERA = Topic("robot/camera/color", ColorFrame, "stream", "robot", "robot front view, JPEG")
ESTOP = Topic("safety/estop", EStop, "event", "robot", "latch the e-stop (anyone)")
ESTOP_RESET = Topic("safety/estop_reset", EStopReset, "event", "robot", "clear it (operator)")
SAFETY_STATE = Topic("safety/state", SafetyState, "event", "robot", "servo bridge safety chain")
HEALTH = Topic("health/{service}", Health, "stream", "operator", "per-service health, 1 Hz")
PARAMS_CHANGED = Topic(
    "params/{service}/changed",
    ParamReply,
    "event",
    "operator",
    "a service's settings after a live set took effect",
)

TOPICS: tuple[Topic[Message], ...] = (
    COLOR,
    DEPTH,
    CAMERA_INFO,
    LANDMARKS,
    GESTURE,
    ENROL,
    HAND_POSE,
    MODE_STATE,
    PREVIEW,
    PREVIEW_CONFIRM,
    BODY_COMMAND,
    JOINT_TARGETS,
    JOINT_STATES,
    BODY_STATE,
    ROBOT_CAMERA,
    ESTOP,
    ESTOP_RESET,
    SAFETY_STATE,
    HEALTH,
    PARAMS_CHANGED,
)

MODES_QUERY = "modes/query"
"""Queryable (not a topic): replies with the current ModeState."""
CLOCK_QUERY = "clock/query"
"""Queryable (not a topic) on the robot: replies with a ClockReply stamped by the robot's clock,
so the operator side can measure the offset between the two machines' clocks."""
ALIVE = "alive/{service}"
"""Liveliness tokens, one per running service."""


QUERIES: dict[str, type[Message]] = {MODES_QUERY: ModeState, CLOCK_QUERY: ClockReply}
"""Every queryable (not a topic) and the message type of its replies."""


PARAMS = "params/{service}"
"""Queryable served by every service's loop: a query (optionally with a ParamRequest naming one
setting) replies with a ParamReply holding the service's live settings."""
PARAMS_SET = "params/{service}/set"
"""Queryable: a ParamRequest sets one setting, applied at a tick boundary; the ParamReply holds
the new value or a one-line error. A key of its own, so the robot's access control can allow
gets and sets to different identities (sets: the operator only). After each set that took
effect the service publishes all its settings on ``PARAMS_CHANGED``, so whatever depends on
them (modes' prediction of the gait) follows without asking again."""
PARAM_MESSAGES: dict[str, tuple[type[Message], type[Message]]] = {
    PARAMS: (ParamRequest, ParamReply),
    PARAMS_SET: (ParamRequest, ParamReply),
}
"""The parameter queryables: (request, reply) message types."""


def params_key(robot: str, service: str) -> str:
    return f"{ROOT}/{check_chunk(robot)}/params/{check_chunk(service)}"


def params_set_key(robot: str, service: str) -> str:
    return f"{params_key(robot, service)}/set"


def alive_key(robot: str, service: str) -> str:
    return f"{ROOT}/{check_chunk(robot)}/alive/{check_chunk(service)}"


def modes_query_key(robot: str) -> str:
    return f"{ROOT}/{check_chunk(robot)}/{MODES_QUERY}"


def clock_query_key(robot: str) -> str:
    return f"{ROOT}/{check_chunk(robot)}/{CLOCK_QUERY}"


def topic_for_key(robot: str, key: str) -> Topic[Message] | None:
    """The topic whose template matches a concrete key, if any."""
    prefix = f"{ROOT}/{robot}/"
    if not key.startswith(prefix):
        return None
    rest = key[len(prefix) :].split("/")
    for topic in TOPICS:
        parts = topic.name.split("/")
        if len(parts) == len(rest) and all(
            p == r or (_PARAM.fullmatch(p) is not None and _CHUNK.match(r))
            for p, r in zip(parts, rest, strict=True)
        ):
            return topic
    return None
