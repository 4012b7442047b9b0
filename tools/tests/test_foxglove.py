"""The Foxglove channels of a recording, read back with the mcap reader and checked against
Foxglove's own JSON schemas; the transform tree against the leg kinematics; the URDF."""

from __future__ import annotations

import base64
import json
from collections import defaultdict
from pathlib import Path
from typing import Any
from xml.etree import ElementTree as ET

import cv2
import jsonschema
import numpy as np
from mcap.reader import make_reader

from hyperpalm_robot.description import JOINT_NAMES, LEGS, ROBOT, side_sign
from hyperpalm_robot.kinematics import leg_fk
from hyperpalm_robot.urdf import build_urdf
from hyperpalm_schemas import (
    BodyState,
    ColorFrame,
    DepthFrame,
    HandLandmarks,
    HandPose,
    Header,
    JointStates,
    encode,
)
from hyperpalm_schemas.rotations import quat_to_matrix
from hyperpalm_tools import foxglove_view
from hyperpalm_tools.mcap_io import McapRecorder, RecordOptions

Q = [0.1, 0.6, -1.3, -0.2, 0.8, -1.5, 0.05, 0.7, -1.2, 0.0, 0.9, -1.6]


def _h(seq: int) -> Header:
    return Header(source="t", seq=seq, stamp_ns=2_000_000_000 + seq, origin_stamp_ns=2_000_000_000)


def _session() -> list[tuple[str, bytes]]:
    y, x = np.mgrid[0:96, 0:128]
    image = np.stack([x, y, x], axis=-1).astype(np.uint8)
    depth = (500 + x + y).astype(np.uint16)
    world = [(0.01 * i, -0.005 * i, 0.002 * i) for i in range(21)]
    px = [(10.0 + i, 20.0 + i, 0.0) for i in range(21)]
    jpeg = np.frombuffer(cv2.imencode(".jpg", image)[1], np.uint8)
    zeros = [0.0] * 12
    msgs = [
        ("camera/color", ColorFrame(header=_h(1), camera="demo", encoding="bgr8", width=128,
                                    height=96, image=image)),
        ("camera/depth", DepthFrame(header=_h(1), camera="demo", frame_seq=1, width=128, height=96,
                                    depth_scale_m=0.001, depth=depth)),
        ("robot/camera/color", ColorFrame(header=_h(2), camera="robot", encoding="jpeg",
                                          width=128, height=96,
                                          jpeg=jpeg)),
        ("robot/body_state", BodyState(header=_h(3), position_m=(0.5, 0.1, 0.2),
                                       quaternion_wxyz=(0.9950042, 0.0, 0.0, 0.0998334),
                                       euler_deg=(0.0, 0.0, 11.46))),
        ("robot/joint_states", JointStates(header=_h(4), positions_rad=Q, velocities_rps=zeros,
                                           efforts_nm=zeros, torque_enabled=True)),
        ("hand/pose", HandPose(header=_h(5), frame_seq=1, valid=True,
                               position_m=(0.05, -0.02, 0.45),
                               quaternion_wxyz=(1.0, 0.0, 0.0, 0.0))),
        ("hand/landmarks", HandLandmarks(header=_h(6), frame_seq=1, image_width=128,
                                         image_height=96,
                                         detected=True, points_px=px, world_m=world,
                                         handedness="Right", score=0.9)),
    ]  # fmt: skip
    return [(f"hyperpalm/hp1/{k}", encode(m)) for k, m in msgs]


def _read(path: Path) -> dict[str, list[tuple[str, bytes, Any]]]:
    """topic -> [(schema name, schema data, decoded JSON message)]"""
    out: dict[str, list[tuple[str, bytes, Any]]] = defaultdict(list)
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            if channel.message_encoding == "json" and schema is not None:
                out[channel.topic].append((schema.name, schema.data, json.loads(message.data)))
    return out


def _recorded(tmp_path: Path) -> dict[str, list[tuple[str, bytes, Any]]]:
    path = tmp_path / "fox.mcap"
    with open(path, "wb") as f:
        rec = McapRecorder(f, RecordOptions(preview_hz=0.0))
        for i, (key, payload) in enumerate(_session()):
            rec.write(key, payload, 1_000 + i)
        rec.finish()
    return _read(path)


def test_foxglove_channels_follow_foxglove_schemas(tmp_path: Path) -> None:
    got = _recorded(tmp_path)
    expected = {
        foxglove_view.HAND_IMAGE: "foxglove.CompressedImage",
        foxglove_view.ROBOT_IMAGE: "foxglove.CompressedImage",
        foxglove_view.HAND_DEPTH: "foxglove.RawImage",
        foxglove_view.TF: "foxglove.FrameTransforms",
        foxglove_view.HAND_SKELETON: "foxglove.SceneUpdate",
    }
    for topic, name in expected.items():
        assert got[topic], f"no messages on {topic}"
        schema = foxglove_view.schema(name.removeprefix("foxglove."))
        assert schema["title"] == name
        for schema_name, data, body in got[topic]:
            assert schema_name == name and json.loads(data) == schema
            jsonschema.validate(body, schema)
            # every field the schema names is there, no others
            assert set(body) == set(schema["properties"]), (
                topic,
                set(body) ^ set(schema["properties"]),
            )


def test_images_decode_to_the_recorded_pictures(tmp_path: Path) -> None:
    got = _recorded(tmp_path)
    ((_n, _d, img),) = got[foxglove_view.HAND_IMAGE]
    pixels = cv2.imdecode(np.frombuffer(base64.b64decode(img["data"]), np.uint8), cv2.IMREAD_COLOR)
    assert pixels is not None and pixels.shape == (96, 128, 3)
    assert img["frame_id"] == "hand_camera"
    ((_n, _d, depth),) = got[foxglove_view.HAND_DEPTH]
    d = np.frombuffer(base64.b64decode(depth["data"]), "<u2").reshape(
        depth["height"], depth["width"]
    )
    y, x = np.mgrid[0:96:4, 0:128:4]
    assert (d == 500 + x + y).all() and depth["encoding"] == "16UC1"
    ((_n, _d, desc),) = got[foxglove_view.ROBOT_DESCRIPTION]
    assert desc["data"] == build_urdf()


def _compose(transforms: list[dict[str, Any]], child: str, root: str) -> np.ndarray:
    """The 4x4 pose of ``child`` in ``root`` from a list of FrameTransform dicts."""
    by_child = {t["child_frame_id"]: t for t in transforms}
    m = np.eye(4)
    frame = child
    while frame != root:
        t = by_child[frame]
        r = t["rotation"]
        step = np.eye(4)
        step[:3, :3] = quat_to_matrix([r["w"], r["x"], r["y"], r["z"]])
        step[:3, 3] = [t["translation"][a] for a in "xyz"]
        m = step @ m
        frame = t["parent_frame_id"]
    return m


def test_transform_tree_puts_the_feet_where_the_kinematics_does(tmp_path: Path) -> None:
    got = _recorded(tmp_path)
    tfs = [t for _n, _d, body in got[foxglove_view.TF] for t in body["transforms"]]
    for i, leg in enumerate(LEGS):
        foot = _compose(tfs, f"{leg}_foot", "trunk")[:3, 3]
        want = np.asarray(ROBOT.hip_position(leg)) + leg_fk(
            np.array(Q[3 * i : 3 * i + 3]), side_sign(leg)
        )
        assert np.allclose(foot, want, atol=1e-6), leg
    trunk = _compose(tfs, "trunk", "world")
    assert np.allclose(trunk[:3, 3], (0.5, 0.1, 0.2))
    hand = _compose(tfs, "hand", "hand_camera")
    assert np.allclose(hand[:3, 3], (0.05, -0.02, 0.45))
    cam = _compose(tfs, "front_camera", "trunk")
    assert np.allclose(cam[:3, :3] @ [0, 0, 1], [1, 0, 0])  # looks forward
    assert np.allclose(cam[:3, :3] @ [0, 1, 0], [0, 0, -1])  # image down is down


def test_hand_skeleton_has_every_landmark_around_the_hand(tmp_path: Path) -> None:
    got = _recorded(tmp_path)
    ((_n, _d, scene),) = got[foxglove_view.HAND_SKELETON]
    entity = scene["entities"][0]
    assert entity["frame_id"] == "hand_camera" and len(entity["spheres"]) == 21
    first = entity["spheres"][0]["pose"]["position"]
    assert np.allclose([first["x"], first["y"], first["z"]], (0.05, -0.02, 0.45))
    assert len(entity["lines"][0]["points"]) == 2 * len(foxglove_view.HAND_CONNECTIONS)


def test_urdf_has_the_descriptions_joints_and_limits() -> None:
    root = ET.fromstring(build_urdf())
    joints = {j.get("name"): j for j in root.iter("joint") if j.get("type") == "revolute"}
    assert list(joints) == list(JOINT_NAMES)
    for name, lim in zip(JOINT_NAMES, ROBOT.joint_limits(), strict=True):
        el = joints[name].find("limit")
        assert el is not None
        assert float(el.get("lower", "nan")) == lim.lower_rad
        assert float(el.get("upper", "nan")) == lim.upper_rad
    links = {link.get("name") for link in root.iter("link")}
    for j in root.iter("joint"):
        parent, child = j.find("parent"), j.find("child")
        assert parent is not None and child is not None
        assert parent.get("link") in links and child.get("link") in links


def test_snapshot_draws_every_panel_from_the_foxglove_channels(tmp_path: Path) -> None:
    from hyperpalm_tools.snapshot import PANEL, render

    path = tmp_path / "fox.mcap"
    with open(path, "wb") as f:
        rec = McapRecorder(f, RecordOptions(preview_hz=0.0))
        for i, (key, payload) in enumerate(_session()):
            rec.write(key, payload, 1_000_000_000 + i)
        rec.finish()
    img = render(path, at_s=1.0)
    w, h = PANEL
    tiles = [img[4 + 26 : 4 + 26 + h, 4 : 4 + w], img[4 + 26 : 4 + 26 + h, 4 + w : 4 + 2 * w],
             img[4 + 52 + h : 4 + 52 + 2 * h, 4 : 4 + w]]  # fmt: skip
    for tile in tiles:  # the two images and the depth, not the blank stand-in
        assert tile.std() > 5.0
    scene = img[4 + 52 + h : 4 + 52 + 2 * h, 4 + w : 4 + 2 * w]
    assert (scene[..., 2] > 180).sum() > 100  # the robot's orange thighs are drawn


def test_previews_are_scaled_down_and_still_the_picture(tmp_path: Path) -> None:
    y, x = np.mgrid[0:480, 0:640]
    image = np.stack([x // 3, y // 2, (x + y) // 5], axis=-1).astype(np.uint8)
    frame = ColorFrame(header=_h(1), camera="demo", encoding="bgr8", width=640, height=480,
                       image=image)  # fmt: skip
    path = tmp_path / "big.mcap"
    with open(path, "wb") as f:
        rec = McapRecorder(f, RecordOptions(preview_hz=0.0))
        rec.write("hyperpalm/hp1/camera/color", encode(frame), 1_000)
        rec.finish()
    ((_n, _d, img),) = _read(path)[foxglove_view.HAND_IMAGE]
    jsonschema.validate(img, foxglove_view.schema("CompressedImage"))
    raw = base64.b64decode(img["data"])
    pixels = cv2.imdecode(np.frombuffer(raw, np.uint8), cv2.IMREAD_COLOR)
    assert pixels is not None and pixels.shape == (240, 320, 3)
    small = cv2.resize(image, (320, 240), interpolation=cv2.INTER_AREA)
    assert np.abs(pixels.astype(int) - small.astype(int)).mean() < 3.0


def test_json_plots_keep_six_significant_digits(tmp_path: Path) -> None:
    got = _recorded(tmp_path)
    ((_n, _d, body),) = got["hyperpalm/hp1/robot/body_state/json"]
    assert body["quaternion_wxyz"] == [0.995004, 0.0, 0.0, 0.0998334]
    assert body["position_m"] == [0.5, 0.1, 0.2]
    assert body["header"]["stamp_ns"] == _h(3).stamp_ns  # ints are kept whole
