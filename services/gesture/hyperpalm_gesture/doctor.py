"""``hyperpalm doctor``'s check of the hand model bundle (entry point ``hyperpalm.doctor``)."""

from __future__ import annotations

from pathlib import Path

from hyperpalm_gesture.model_bundle import BundleError, default_task_path, verify_task
from hyperpalm_gesture.settings import GestureSettings

Row = tuple[str, str, str]
"""(status: ok / warn / FAIL, check, detail)."""


def check(robot: str = "", calibration: Path | None = None) -> list[Row]:
    """The HandLandmarker bundle the gesture service loads (it never downloads one)."""
    try:
        path = GestureSettings().task_path or default_task_path()
    except ValueError:
        path = default_task_path()  # the configuration check says what is wrong with it
    if not path.is_file():
        return [
            ("FAIL", "hand model", f"{path} missing: run `make hand-model` (once, with network)")
        ]
    try:
        verify_task(path)
    except (BundleError, OSError, ValueError) as exc:
        return [("FAIL", "hand model", f"{path}: {exc}; rebuild with `make hand-model`")]
    return [("ok", "hand model", f"{path} ({path.stat().st_size / 1e6:.1f} MB, verified)")]
