"""What the installs put in an environment: the runtime only what runs, and one OpenCV.

The sets come from the lock (``uv export``, markers evaluated for this machine), the commands
from ``make -n``: what `make demo` and `make test` would really run.
"""

from __future__ import annotations

import importlib.metadata
import subprocess
import sys
import tomllib
from pathlib import Path

from packaging.markers import Marker
from packaging.requirements import Requirement

ROOT = Path(__file__).resolve().parent.parent
DEV_TOOLS = {"ruff", "mypy", "pytest", "playwright", "hypothesis"}
OPENCV = {"opencv-python", "opencv-python-headless", "opencv-contrib-python",
          "opencv-contrib-python-headless"}  # fmt: skip


def _make_n(target: str) -> str:
    out = subprocess.run(
        ["make", "-n", "--no-print-directory", target],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=60,
        check=True,
    )
    return out.stdout


def _sync_args(target: str) -> list[str]:
    # the sync itself; a line with `||` is the cv2 repair after it
    (line,) = [ln for ln in _make_n(target).splitlines() if " uv sync " in ln and "||" not in ln]
    return line.split()[line.split().index("sync") + 1 :]


def _locked_set(sync_args: list[str]) -> set[str]:
    """The distributions ``uv sync`` with these arguments installs here, from the lock."""
    keep = [a for a in sync_args if a not in ("--inexact",)]
    out = subprocess.run(
        [sys.executable, "-m", "uv", "export", *keep, "--no-hashes", "--no-emit-workspace"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
        check=True,
    ).stdout
    names = set()
    for line in out.splitlines():
        if not line.strip() or line.lstrip().startswith(("#", "-")):
            continue
        req, _, marker = line.partition(";")
        if not marker.strip() or Marker(marker.strip()).evaluate():
            names.add(Requirement(req.strip()).name.lower())
    return names


def test_make_demo_installs_only_what_runs() -> None:
    args = _sync_args("demo")
    assert "--no-dev" in args and "--all-extras" not in args, args
    runtime = _locked_set(args)
    assert not runtime & DEV_TOOLS, sorted(runtime & DEV_TOOLS)
    # what the demo runs: the bus, the hand model, the gesture model, the sim, the settings
    assert {"eclipse-zenoh", "mediapipe", "onnxruntime", "mujoco", "pydantic-settings"} <= runtime


def test_make_test_adds_the_dev_tools() -> None:
    assert "install" in _make_n("test")  # `make test` depends on `make install`
    dev = _locked_set(_sync_args("install"))
    assert dev >= DEV_TOOLS, sorted(DEV_TOOLS - dev)


def test_one_opencv_in_every_install() -> None:
    for target in ("demo", "install"):
        found = _locked_set(_sync_args(target)) & OPENCV
        assert found == {"opencv-python-headless"}, (target, found)
    installed = {
        d.metadata["Name"].lower()
        for d in importlib.metadata.distributions()
        if d.metadata["Name"].lower() in OPENCV
    }
    assert installed == {"opencv-python-headless"}, installed


def test_the_operator_image_drops_mediapipes_opencv_as_the_lock_does() -> None:
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    lock_overrides = set(pyproject["tool"]["uv"]["override-dependencies"])
    image_file = ROOT / "docker" / "opencv-override.txt"
    image_overrides = {
        ln.strip() for ln in image_file.read_text().splitlines() if ln.strip() and ln[0] != "#"
    }
    assert image_overrides == lock_overrides
    assert any(Requirement(r).name == "opencv-contrib-python" for r in lock_overrides)
    dockerfile = (ROOT / "docker" / "operator.Dockerfile").read_text().replace("\\\n", " ")
    assert "uv pip install --system --no-cache --override docker/opencv-override.txt" in dockerfile


def test_mediapipe_runs_on_the_headless_opencv() -> None:
    # mediapipe's one use of cv2 (its drawing utilities) imports and draws with the headless build
    code = (
        "import numpy as np, cv2\n"
        "from mediapipe.tasks.python.vision import drawing_utils as du\n"
        "img = np.zeros((32, 32, 3), np.uint8)\n"
        "cv2.circle(img, (16, 16), 4, (0, 255, 0), -1)\n"
        "assert img[16, 16, 1] == 255 and hasattr(du, 'draw_landmarks')\n"
        "print(cv2.__file__)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True
    )
    assert "cv2" in out.stdout
