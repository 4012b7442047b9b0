"""The landmarker-alone measure runs the service's landmarker over saved frames."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np

ASSETS = Path(__file__).resolve().parents[2] / "camera" / "hyperpalm_camera" / "assets"


def test_cost_times_every_frame_but_the_first_and_finds_the_hands(
    task_path: Path, tmp_path: Path
) -> None:
    photo = cv2.imread(str(ASSETS / "open.jpg"))
    assert photo is not None
    canvas = np.zeros((480, 640, 3), np.uint8)
    h, w = min(photo.shape[0], 480), min(photo.shape[1], 640)
    canvas[:h, :w] = photo[:h, :w]
    images = np.stack([canvas] * 6 + [np.zeros_like(canvas)] * 2)
    frames = tmp_path / "frames.npz"
    np.savez(frames, images=images, stamps_ms=np.arange(8) * 33)
    out = tmp_path / "cost.json"
    subprocess.run(
        [sys.executable, "-m", "hyperpalm_gesture.cost", str(frames), "--out", str(out),
         "--passes", "2"],
        check=True, timeout=300, env={"HYPERPALM_GESTURE_TASK_PATH": str(task_path),
                                      **_env()},
    )  # fmt: skip
    r = json.loads(out.read_text())
    assert r["frames"] == 15  # 2 passes of 8, the very first left out
    assert 10 <= r["hands_found"] <= 12  # the photo's hand in 5-6 of 7/8 frames per pass
    assert r["wall_ms"]["n"] == 15 and r["wall_ms"]["p50"] > 0.0
    assert r["process_cpu_ms"]["p50"] > 0.0 and r["threads"] >= 1


def _env() -> dict[str, str]:
    import os

    return {k: v for k, v in os.environ.items() if k != "HYPERPALM_GESTURE_TASK_PATH"}
