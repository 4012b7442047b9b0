"""HyperPalm messages as Foxglove's well-known schemas (JSON encoding), for recordings and the
live view: images, depth, the transform tree (robot body and legs, hand pose) and the hand.

``FoxgloveView.add(key, message)`` returns the Foxglove messages that one bus message gives,
as ``(topic, schema name, JSON-ready dict)``; images and the skeleton are throttled to
``preview_hz``, the transforms to ``plot_hz``.
"""

from __future__ import annotations

import base64
import json
from dataclasses import dataclass
from functools import cache
from importlib import resources
from typing import Any

import cv2
import numpy as np

from hyperpalm_robot.tree import Joint, chain
from hyperpalm_robot.urdf import build_urdf
from hyperpalm_schemas import (
    BodyState,
    ColorFrame,
    DepthFrame,
    HandLandmarks,
    HandPose,
    JointStates,
    Message,
    keys,
)
from hyperpalm_schemas.rotations import axis_angle_to_quat

SCHEMAS = ("CompressedImage", "RawImage", "FrameTransforms", "SceneUpdate")
"""The Foxglove schemas used, kept as JSON beside this module (MIT, see its LICENSE)."""

HAND_IMAGE = "/hand_camera/image"
HAND_DEPTH = "/hand_camera/depth"
ROBOT_IMAGE = "/robot_camera/image"
TF = "/tf"
HAND_SKELETON = "/hand/skeleton"
ROBOT_DESCRIPTION = "/robot_description"
DESCRIPTION_SCHEMA = {
    "title": "std_msgs/String",
    "type": "object",
    "properties": {"data": {"type": "string", "description": "the robot's URDF"}},
}

HAND_CONNECTIONS: tuple[tuple[int, int], ...] = (
    (0, 1), (1, 2), (2, 3), (3, 4), (0, 5), (5, 6), (6, 7), (7, 8), (5, 9), (9, 10),
    (10, 11), (11, 12), (9, 13), (13, 14), (14, 15), (15, 16), (13, 17), (0, 17), (17, 18),
    (18, 19), (19, 20),
)  # fmt: skip
"""MediaPipe's hand skeleton: wrist 0, thumb 1-4, index 5-8, middle 9-12, ring 13-16, pinky."""

Out = tuple[str, str, dict[str, Any]]


@cache
def schema(name: str) -> dict[str, Any]:
    """Foxglove's JSON schema ``foxglove.<name>``."""
    text = resources.files("hyperpalm_tools").joinpath(f"foxglove_schemas/{name}.json")
    return dict(json.loads(text.read_text()))


def stamp(ns: int) -> dict[str, int]:
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _b64(data: bytes) -> str:
    return base64.b64encode(data).decode("ascii")


def _pose(xyz: Any, quat_wxyz: Any) -> dict[str, Any]:
    w, x, y, z = (float(c) for c in quat_wxyz)
    return {
        "position": dict(zip("xyz", (float(c) for c in xyz), strict=True)),
        "orientation": {"x": x, "y": y, "z": z, "w": w},
    }


def transform(ns: int, parent: str, child: str, xyz: Any, quat_wxyz: Any) -> dict[str, Any]:
    """One foxglove.FrameTransform."""
    pose = _pose(xyz, quat_wxyz)
    return {
        "timestamp": stamp(ns),
        "parent_frame_id": parent,
        "child_frame_id": child,
        "translation": pose["position"],
        "rotation": pose["orientation"],
    }


def encode_jpeg(image: np.ndarray, quality: int) -> bytes:
    """BGR pixels as JPEG with optimised Huffman tables (the same pixels, ~20 % fewer bytes)."""
    params = [cv2.IMWRITE_JPEG_QUALITY, quality, cv2.IMWRITE_JPEG_OPTIMIZE, 1]
    ok, buf = cv2.imencode(".jpg", image, params)
    if not ok:
        raise ValueError("JPEG encoding failed")
    return buf.tobytes()


def jpeg_of(frame: ColorFrame, quality: int = 75) -> bytes:
    """The frame as JPEG bytes (as it came if it is one already)."""
    if frame.encoding == "jpeg":
        assert frame.jpeg is not None
        return bytes(frame.jpeg)
    assert frame.image is not None
    return encode_jpeg(frame.image, quality)


def preview_jpeg(frame: ColorFrame, width: int, jpeg: bytes | None, quality: int = 60) -> bytes:
    """The frame as JPEG at most ``width`` pixels wide (0: as it is; ``jpeg``: the frame's
    own JPEG if the caller has it, used as it is when no scaling is needed)."""
    if width <= 0 or frame.width <= width:
        return jpeg if jpeg is not None else jpeg_of(frame, quality)
    image: np.ndarray | None = frame.image
    if image is None:
        assert frame.jpeg is not None
        image = cv2.imdecode(np.frombuffer(bytes(frame.jpeg), np.uint8), cv2.IMREAD_COLOR)
        if image is None:
            raise ValueError("undecodable JPEG frame")
    height = max(1, round(frame.height * width / frame.width))
    return encode_jpeg(cv2.resize(image, (width, height), interpolation=cv2.INTER_AREA), quality)


def compressed_image(frame: ColorFrame, frame_id: str, jpeg: bytes) -> dict[str, Any]:
    return {
        "timestamp": stamp(frame.header.stamp_ns),
        "frame_id": frame_id,
        "data": _b64(jpeg),
        "format": "jpeg",
    }


def raw_depth(frame: DepthFrame, frame_id: str, step: int) -> dict[str, Any]:
    """Depth as foxglove.RawImage 16UC1, every ``step``-th pixel each way (a preview)."""
    d = np.ascontiguousarray(frame.depth[::step, ::step]).astype("<u2")
    h, w = d.shape
    return {
        "timestamp": stamp(frame.header.stamp_ns),
        "frame_id": frame_id,
        "width": w,
        "height": h,
        "encoding": "16UC1",
        "step": 2 * w,
        "data": _b64(d.tobytes()),
    }


def robot_transforms(ns: int, joints: JointStates, body: BodyState | None) -> dict[str, Any]:
    """world -> trunk (from the body state, if any) and one transform per URDF joint."""
    out = []
    if body is not None:
        out.append(transform(ns, "world", "trunk", body.position_m, body.quaternion_wxyz))
    angles = dict(zip(joints.names, joints.positions_rad, strict=True))
    for j in _chain():
        if j.axis is None:
            out.append(transform(ns, j.parent, j.child, j.xyz, j.quat_wxyz))
        else:
            q = axis_angle_to_quat(j.axis, angles[j.name])
            out.append(transform(ns, j.parent, j.child, j.xyz, q))
    return {"transforms": out}


@cache
def _chain() -> tuple[Joint, ...]:
    return tuple(chain())


def hand_skeleton(lm: HandLandmarks, centre_m: tuple[float, float, float]) -> dict[str, Any]:
    """The 21 world landmarks around ``centre_m`` in the hand camera frame: joints as spheres,
    bones as a line list (an empty entity when no hand is seen)."""
    ns = lm.header.stamp_ns
    points = []
    if lm.detected and lm.world_m is not None:
        c = np.asarray(centre_m, dtype=float)
        points = [{"x": float(p[0]), "y": float(p[1]), "z": float(p[2])} for p in lm.world_m + c]
    colour = {"r": 0.1, "g": 0.9, "b": 0.3, "a": 1.0}
    identity = _pose((0, 0, 0), (1, 0, 0, 0))
    lines = []
    spheres = []
    if points:
        lines.append(
            {
                "type": 2,
                "pose": identity,
                "thickness": 0.004,
                "scale_invariant": False,
                "points": [points[i] for pair in HAND_CONNECTIONS for i in pair],
                "color": colour,
                "colors": [],
                "indices": [],
            }
        )
        spheres = [
            {
                "pose": _pose((p["x"], p["y"], p["z"]), (1, 0, 0, 0)),
                "size": {"x": 0.01, "y": 0.01, "z": 0.01},
                "color": {"r": 0.95, "g": 0.3, "b": 0.2, "a": 1.0},
            }
            for p in points
        ]
    entity = {
        "timestamp": stamp(ns),
        "frame_id": "hand_camera",
        "id": "hand",
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": False,
        "metadata": [{"key": "handedness", "value": lm.handedness or ""}],
        "arrows": [],
        "cubes": [],
        "spheres": spheres,
        "cylinders": [],
        "lines": lines,
        "triangles": [],
        "texts": [],
        "models": [],
    }
    return {"deletions": [], "entities": [entity]}


@dataclass
class _Throttle:
    period_ns: int
    last_ns: int = -(1 << 62)

    def due(self, now_ns: int) -> bool:
        if now_ns - self.last_ns < self.period_ns:
            return False
        self.last_ns = now_ns
        return True


class FoxgloveView:
    """Turns bus messages into Foxglove messages, remembering what a later one needs."""

    def __init__(
        self,
        robot: str,
        preview_hz: float = 10.0,
        plot_hz: float = 20.0,
        depth_step: int = 4,
        preview_width: int = 0,
    ) -> None:
        self._keys = {
            keys.COLOR.key(robot): "color",
            keys.ROBOT_CAMERA.key(robot): "robot_color",
            keys.DEPTH.key(robot): "depth",
            keys.JOINT_STATES.key(robot): "joints",
            keys.BODY_STATE.key(robot): "body",
            keys.HAND_POSE.key(robot): "pose",
            keys.LANDMARKS.key(robot): "landmarks",
        }
        period = int(1e9 / preview_hz) if preview_hz > 0 else 0
        pictures = ("color", "robot_color", "depth", "landmarks")
        self._throttles = {k: _Throttle(period) for k in pictures}
        plot = int(1e9 / plot_hz) if plot_hz > 0 else 0
        self._throttles |= {k: _Throttle(plot) for k in ("joints", "pose")}
        self._depth_step = depth_step
        self._preview_width = preview_width
        self._body: BodyState | None = None
        self._hand_m: tuple[float, float, float] = (0.0, 0.0, 0.5)
        self.description_sent = False

    def wants(self, key: str) -> bool:
        return key in self._keys

    def description(self) -> Out:
        self.description_sent = True
        return ROBOT_DESCRIPTION, "std_msgs/String", {"data": build_urdf()}

    def add(self, key: str, msg: Message, now_ns: int, jpeg: bytes | None = None) -> list[Out]:
        """The Foxglove messages for ``msg`` received on ``key`` (``jpeg``: the frame's JPEG
        if the caller has already encoded it)."""
        kind = self._keys.get(key)
        out: list[Out] = []
        if kind in ("color", "robot_color") and isinstance(msg, ColorFrame):
            if self._throttles[kind].due(now_ns):
                topic, frame_id = (
                    (HAND_IMAGE, "hand_camera")
                    if kind == "color"
                    else (ROBOT_IMAGE, "front_camera")
                )
                data = preview_jpeg(msg, self._preview_width, jpeg)
                out.append(
                    (topic, "foxglove.CompressedImage", compressed_image(msg, frame_id, data))
                )
        elif kind == "depth" and isinstance(msg, DepthFrame):
            if self._throttles["depth"].due(now_ns):
                depth = raw_depth(msg, "hand_camera", self._depth_step)
                out.append((HAND_DEPTH, "foxglove.RawImage", depth))
        elif kind == "body" and isinstance(msg, BodyState):
            self._body = msg
        elif kind in self._throttles and not self._throttles[kind].due(now_ns):
            pass
        elif kind == "joints" and isinstance(msg, JointStates):
            tf = robot_transforms(msg.header.stamp_ns, msg, self._body)
            out.append((TF, "foxglove.FrameTransforms", tf))
        elif kind == "pose" and isinstance(msg, HandPose) and msg.valid:
            self._hand_m = msg.position_m
            tf = transform(
                msg.header.stamp_ns, "hand_camera", "hand", msg.position_m, msg.quaternion_wxyz
            )
            out.append((TF, "foxglove.FrameTransforms", {"transforms": [tf]}))
        elif kind == "landmarks" and isinstance(msg, HandLandmarks):
            scene = hand_skeleton(msg, self._hand_m)
            out.append((HAND_SKELETON, "foxglove.SceneUpdate", scene))
        return out
