"""The robot side installs and runs without mediapipe, onnxruntime or the tools.

It installs exactly what the robot image installs (``workspace.install_set``, from the service
manifests; tests/test_compose.py checks the Dockerfile against the same set), then starts every
robot-side service with its manifest's no-hardware settings.
"""

from __future__ import annotations

import os
import subprocess
import sys
from functools import partial
from pathlib import Path
from typing import Any

import pytest

from hyperpalm_runtime import manifest
from hyperpalm_runtime.channels import Latest
from hyperpalm_runtime.testing import loopback_router, peer_env, peer_settings, wait_for
from hyperpalm_runtime.zenoh_bus import ZenohBus
from hyperpalm_schemas import keys
from hyperpalm_tools import workspace

pytestmark = [pytest.mark.integration, pytest.mark.slow]
ROOT = Path(__file__).resolve().parent.parent
ROBOT = tuple(m for m in manifest.installed() if m.side == "robot")
NOT_ON_THE_ROBOT = ["mediapipe", "onnxruntime", "hyperpalm_tools", "mcap", "cryptography"]
NOT_LOADED = [*NOT_ON_THE_ROBOT, "cv2"]
"""OpenCV may be installed (the robot camera's USB webcam extra) but no service loads it
unless that camera is chosen."""


@pytest.fixture(scope="module")
def slim_python(tmp_path_factory: pytest.TempPathFactory) -> Path:
    venv = tmp_path_factory.mktemp("slim") / "venv"
    uv = [sys.executable, "-m", "uv"]
    env = {**os.environ, "UV_LINK_MODE": "copy"}
    subprocess.run([*uv, "venv", "-q", "--python", sys.executable, str(venv)], check=True, env=env)
    python = venv / "bin" / "python"
    packages = sorted(str(ROOT / p) for p in workspace.install_set(ROOT, "robot", ROBOT))
    subprocess.run(
        [*uv, "pip", "install", "-q", "--python", str(python), *packages],
        check=True,
        env=env,
        timeout=600,
    )
    return python


def _has_value(slot: Latest[Any]) -> bool:
    return slot.peek() is not None


def _fake_env(m: manifest.ServiceManifest) -> dict[str, str]:
    prefix = str(m.settings_class().model_config.get("env_prefix", ""))
    return {(prefix + k).upper(): str(v) for k, v in m.fake.items()}


def test_the_robot_side_has_every_robot_service_and_no_operator_package(
    slim_python: Path,
) -> None:
    names = sorted(m.name for m in ROBOT)
    modules = [m.service.split(":")[0] for m in ROBOT]
    code = (
        "import importlib, importlib.util, sys\n"
        "from hyperpalm_runtime import manifest\n"
        f"assert sorted(m.name for m in manifest.installed()) == {names!r}\n"
        f"for mod in {modules!r}: importlib.import_module(mod)\n"
        f"bad = [m for m in {NOT_ON_THE_ROBOT!r} if importlib.util.find_spec(m)]\n"
        f"loaded = [m for m in sys.modules if m.split('.')[0] in {NOT_LOADED!r}]\n"
        "assert not bad and not loaded, (bad, loaded)\n"
    )
    subprocess.run([str(slim_python), "-c", code], check=True, timeout=120)


def test_every_robot_service_starts_and_reports(slim_python: Path) -> None:
    with loopback_router() as endpoint:
        bus = ZenohBus(peer_settings(endpoint))
        reporting: set[str] = set()
        bus.subscribe_raw(
            keys.HEALTH.pattern(bus.robot), lambda key, _p: reporting.add(key.rsplit("/", 1)[1])
        )
        outputs = {t: bus.latest(t, wake=False) for t in (keys.JOINT_TARGETS, keys.SAFETY_STATE)}
        procs = []
        for m in ROBOT:
            procs.append(
                subprocess.Popen(
                    [str(slim_python), "-m", m.module],
                    env={**peer_env(endpoint), **_fake_env(m)},
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.PIPE,
                    text=True,
                )
            )
        try:
            for topic, slot in outputs.items():
                assert wait_for(partial(_has_value, slot), timeout_s=30), topic.name
            names = {m.name for m in ROBOT}
            assert wait_for(lambda: names <= reporting, timeout_s=30), names - reporting
            assert all(p.poll() is None for p in procs)
        finally:
            for p in procs:
                p.terminate()
            codes = [p.wait(timeout=15) for p in procs]
            bus.close()
        assert codes == [0] * len(procs), [p.stderr.read() if p.stderr else "" for p in procs]
