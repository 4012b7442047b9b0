"""Shared fixtures: the landmarker bundle (built by `make install`; skipped if absent).

The gesture tests read the sample shipped in tests/data, never the shared data folder, so they
run in any clone with or without HYPERPALM_DATA."""

from __future__ import annotations

from pathlib import Path

import pytest

from hyperpalm_gesture.model_bundle import default_task_path
from hyperpalm_gesture.settings import GestureSettings


@pytest.fixture(scope="session")
def task_path() -> Path:
    path = GestureSettings().task_path or default_task_path()
    if not path.is_file():
        pytest.skip("hand landmarker bundle not built (python -m hyperpalm_gesture.model_bundle)")
    return path
