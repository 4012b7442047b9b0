"""A Foxglove-like picture of one instant of a recording, drawn from its Foxglove channels
only (what Foxglove's Image and 3-D panels would show): both camera images, the depth
preview, and a 3-D view of the robot (from ``/tf``) and the hand skeleton.

``python -m hyperpalm_tools.snapshot FILE.mcap OUT.png [--at SECONDS]``. Foxglove itself is
a web application that cannot be fetched here, so this stands in for its screenshot.
"""

from __future__ import annotations

import argparse
import base64
import json
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from mcap.reader import make_reader

from hyperpalm_robot.tree import chain
from hyperpalm_schemas.rotations import quat_to_matrix
from hyperpalm_tools import foxglove_view as fv

PANEL = (480, 360)  # width, height
BG = (38, 33, 30)
TEXT = (235, 235, 235)


def latest(path: Path, at_s: float) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
    """The last message of each Foxglove topic at ``at_s`` into the file, and every transform
    (by child frame) known by then."""
    last: dict[str, Any] = {}
    tf: dict[str, dict[str, Any]] = {}
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        start = summary.statistics.message_start_time if summary and summary.statistics else 0
        topics = [fv.HAND_IMAGE, fv.ROBOT_IMAGE, fv.HAND_DEPTH, fv.TF, fv.HAND_SKELETON]
        for _s, channel, message in reader.iter_messages(
            topics=topics, ending_before=start + int(at_s * 1e9)
        ):
            body = json.loads(message.data)
            if channel.topic == fv.TF:
                tf.update({t["child_frame_id"]: t for t in body["transforms"]})
            else:
                last[channel.topic] = body
    return last, tf


def _image(body: dict[str, Any] | None) -> np.ndarray:
    if body is None:
        return np.full((PANEL[1], PANEL[0], 3), 20, np.uint8)
    data = base64.b64decode(body["data"])
    if "format" in body:
        decoded = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
        img = decoded if decoded is not None else np.full((PANEL[1], PANEL[0], 3), 20, np.uint8)
    else:
        depth = np.frombuffer(data, "<u2").reshape(body["height"], body["width"])
        valid = depth[depth > 0]
        lo, hi = np.percentile(valid, [2, 98]) if valid.size else (0, 1)
        scaled = np.clip((depth.astype(float) - lo) / max(hi - lo, 1) * 255, 0, 255)
        img = cv2.applyColorMap(scaled.astype(np.uint8), cv2.COLORMAP_TURBO)
    return cv2.resize(img, PANEL, interpolation=cv2.INTER_AREA)


def _pose(tf: dict[str, dict[str, Any]], frame: str, root: str) -> np.ndarray | None:
    m = np.eye(4)
    while frame != root:
        t = tf.get(frame)
        if t is None:
            return None
        r, p = t["rotation"], t["translation"]
        step = np.eye(4)
        step[:3, :3] = quat_to_matrix([r["w"], r["x"], r["y"], r["z"]])
        step[:3, 3] = [p["x"], p["y"], p["z"]]
        m = step @ m
        frame = t["parent_frame_id"]
    return m


def _scene(tf: dict[str, dict[str, Any]], skeleton: dict[str, Any] | None) -> np.ndarray:
    """A 3-D panel: the robot in the world, seen from behind and to the left, and the hand
    (in its camera frame) in an inset view."""
    img = np.full((PANEL[1], PANEL[0], 3), BG, np.uint8)
    root = "world" if "trunk" in tf and tf["trunk"]["parent_frame_id"] == "world" else "trunk"
    trunk = _pose(tf, "trunk", root)
    centre = trunk[:3, 3] if trunk is not None else np.zeros(3)
    yaw, pitch = np.radians(-40), np.radians(25)
    cy, sy, cp, sp = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch)
    right = np.array([-sy, cy, 0.0]) * -1
    up = np.array([-sp * cy, -sp * sy, cp])

    def project(p: np.ndarray, scale: float = 520.0) -> tuple[int, int]:
        d = p - centre
        return int(PANEL[0] / 2 + scale * d @ right), int(PANEL[1] * 0.42 - scale * d @ up)

    for i in range(-6, 7):  # the floor grid, 10 cm
        g = 0.1 * i
        z = 0.0
        for ga, gb in (((g, -0.6), (g, 0.6)), ((-0.6, g), (0.6, g))):
            pa = centre.copy()
            pb = centre.copy()
            pa[:2] += ga
            pb[:2] += gb
            pa[2] = pb[2] = z
            cv2.line(img, project(pa), project(pb), (70, 70, 70), 1, cv2.LINE_AA)
    if trunk is not None:
        for j in chain():
            ma, mb = _pose(tf, j.parent, root), _pose(tf, j.child, root)
            if ma is not None and mb is not None:
                colour = (40, 130, 230) if j.child.endswith("lower_link") else (200, 200, 210)
                cv2.line(img, project(ma[:3, 3]), project(mb[:3, 3]), colour, 4, cv2.LINE_AA)
        corners = np.array([[sx * 0.15, sy_ * 0.05, 0.0, 1] for sx, sy_ in
                            ((1, 1), (1, -1), (-1, -1), (-1, 1))])  # fmt: skip
        pts = np.array([project((trunk @ c)[:3]) for c in corners], np.int32)
        cv2.polylines(img, [pts], True, (230, 230, 235), 2, cv2.LINE_AA)
    if skeleton and skeleton["entities"] and skeleton["entities"][0]["lines"]:
        pts3 = skeleton["entities"][0]["lines"][0]["points"]
        xyz = np.array([[p["x"], p["y"], p["z"]] for p in pts3])
        mid = xyz.mean(axis=0)
        box = (PANEL[0] - 150, 10)
        cv2.rectangle(img, box, (PANEL[0] - 10, 150), (60, 55, 50), -1)
        for k in range(0, len(xyz), 2):
            da = (xyz[k] - mid) * 500
            db = (xyz[k + 1] - mid) * 500
            qa = (int(box[0] + 70 + da[0]), int(box[1] + 70 + da[1]))
            qb = (int(box[0] + 70 + db[0]), int(box[1] + 70 + db[1]))
            cv2.line(img, qa, qb, (80, 230, 110), 2, cv2.LINE_AA)
        cv2.putText(img, "/hand/skeleton", (box[0] + 5, 145), cv2.FONT_HERSHEY_SIMPLEX, 0.4,
                    TEXT, 1, cv2.LINE_AA)  # fmt: skip
    return img


def render(path: Path, at_s: float) -> np.ndarray:
    last, tf = latest(path, at_s)
    panels = [
        (fv.HAND_IMAGE, _image(last.get(fv.HAND_IMAGE))),
        (fv.ROBOT_IMAGE, _image(last.get(fv.ROBOT_IMAGE))),
        (fv.HAND_DEPTH, _image(last.get(fv.HAND_DEPTH))),
        ("3D: /tf + /robot_description + /hand/skeleton", _scene(tf, last.get(fv.HAND_SKELETON))),
    ]
    tiles = []
    for title, img in panels:
        bar = np.full((26, PANEL[0], 3), (55, 48, 44), np.uint8)
        cv2.putText(bar, title, (8, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, TEXT, 1, cv2.LINE_AA)
        tiles.append(np.vstack([bar, img]))
    grid = np.vstack([np.hstack(tiles[:2]), np.hstack(tiles[2:])])
    pad = np.full((grid.shape[0] + 8, grid.shape[1] + 8, 3), (25, 22, 20), np.uint8)
    pad[4:-4, 4:-4] = grid
    return pad


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("file")
    p.add_argument("out")
    p.add_argument("--at", type=float, default=10.0, help="seconds into the recording")
    args = p.parse_args(argv)
    cv2.imwrite(args.out, render(Path(args.file), args.at))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
