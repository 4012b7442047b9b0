"""Playback of an image folder (with depth) and of a video file, looped."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from hyperpalm_camera.drivers.playback import PlaybackDriver, list_frames
from hyperpalm_camera.settings import CameraSettings
from hyperpalm_camera_drivers.base import DriverUnavailable


def folder(tmp_path: Path, n: int = 3, depth: bool = True) -> Path:
    for i in range(n):
        cv2.imwrite(str(tmp_path / f"{i:03d}.png"), np.full((240, 320, 3), 10 * i, np.uint8))
        if depth:
            cv2.imwrite(
                str(tmp_path / f"{i:03d}_depth.png"), np.full((240, 320), 400 + i, np.uint16)
            )
    return tmp_path


def test_folder_loops_in_name_order_with_depth(tmp_path: Path) -> None:
    d = PlaybackDriver(CameraSettings(driver="playback", playback_path=folder(tmp_path)))
    intr = d.open()
    assert intr.has_depth and (intr.width, intr.height) == (640, 480)
    caps = [d.grab() for _ in range(7)]
    assert all(c is not None for c in caps)
    values = [int(c.color[0, 0, 0]) for c in caps if c is not None]
    assert values == [0, 10, 20, 0, 10, 20, 0] and d.loops == 2
    first = caps[0]
    assert first is not None and first.depth is not None
    assert first.depth.shape == (480, 640) and first.depth.dtype == np.uint16
    assert int(first.depth[5, 5]) == 400


def test_depth_pngs_are_optional(tmp_path: Path) -> None:
    path = folder(tmp_path, 2, depth=False)
    assert [d for _c, d in list_frames(path)] == [None, None]
    d = PlaybackDriver(CameraSettings(driver="playback", playback_path=path))
    assert not d.open().has_depth
    cap = d.grab()
    assert cap is not None and cap.depth is None


def test_video_file_rewinds_at_the_end(tmp_path: Path) -> None:
    path = tmp_path / "clip.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter.fourcc(*"MJPG"), 30, (640, 480))
    for i in range(4):
        writer.write(np.full((480, 640, 3), 60 * i, np.uint8))
    writer.release()
    d = PlaybackDriver(CameraSettings(driver="playback", playback_path=path))
    assert not d.open().has_depth
    caps = [d.grab() for _ in range(6)]
    assert all(c is not None for c in caps) and d.loops == 1
    levels = [round(float(c.color.mean()) / 60) for c in caps if c is not None]
    assert levels == [0, 1, 2, 3, 0, 1]


def test_missing_path_is_unavailable(tmp_path: Path) -> None:
    with pytest.raises(DriverUnavailable):
        PlaybackDriver(CameraSettings(playback_path=tmp_path / "nope")).open()
    with pytest.raises(DriverUnavailable):
        PlaybackDriver(CameraSettings(playback_path=tmp_path)).open()  # empty folder


def _scene(tmp_path: Path, k: tuple[float, float, float, float], point: np.ndarray) -> Path:
    """A 1280 x 720 colour + depth frame with a bright 3 x 3 dot where ``point`` projects."""
    fx, fy, cx, cy = k
    u, v = fx * point[0] / point[2] + cx, fy * point[1] / point[2] + cy
    color = np.zeros((720, 1280, 3), np.uint8)
    depth = np.zeros((720, 1280), np.uint16)
    iu, iv = round(u), round(v)
    color[iv - 1 : iv + 2, iu - 1 : iu + 2] = 255
    depth[iv - 1 : iv + 2, iu - 1 : iu + 2] = round(point[2] * 1000)
    cv2.imwrite(str(tmp_path / "000.png"), color)
    cv2.imwrite(str(tmp_path / "000_depth.png"), depth)
    return tmp_path


@pytest.mark.parametrize("from_file", [False, True])
def test_known_intrinsics_follow_the_fit_so_points_deproject_where_they_were(
    tmp_path: Path, from_file: bool
) -> None:
    import json

    k = (910.0, 905.0, 652.3, 361.8)
    point = np.array([0.05, -0.03, 0.5])
    path = _scene(tmp_path, k, point)
    if from_file:
        (path / "intrinsics.json").write_text(
            json.dumps(dict(zip(["fx", "fy", "cx", "cy"], k, strict=True)))
        )
        settings = CameraSettings(driver="playback", playback_path=path)
    else:
        settings = CameraSettings(driver="playback", playback_path=path, playback_intrinsics=k)
    d = PlaybackDriver(settings)
    intr = d.open()
    assert (intr.width, intr.height) == (640, 480) and intr.has_depth
    cap = d.grab()
    assert cap is not None and cap.depth is not None
    ys, xs = np.nonzero(cap.color[:, :, 0] > 100)
    u, v = xs.mean(), ys.mean()
    z = float(cap.depth[round(v), round(u)]) * intr.depth_scale_m
    back = np.array([(u - intr.cx) / intr.fx * z, (v - intr.cy) / intr.fy * z, z])
    assert np.linalg.norm(back - point) < 0.002, "within 2 mm of where the point was"


def test_a_broken_intrinsics_file_is_refused(tmp_path: Path) -> None:
    path = folder(tmp_path, 1)
    (path / "intrinsics.json").write_text('{"fx": 500, "fy": 500}')
    with pytest.raises(DriverUnavailable, match="fx, fy, cx, cy"):
        PlaybackDriver(CameraSettings(driver="playback", playback_path=path)).open()
