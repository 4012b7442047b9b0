"""The robot side installs and runs without mediapipe, onnxruntime, opencv or the tools."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from hyperpalm_runtime.testing import loopback_router, peer_env, peer_settings, wait_for
from hyperpalm_runtime.zenoh_bus import ZenohBus
from hyperpalm_schemas import keys

pytestmark = [pytest.mark.integration, pytest.mark.slow]
ROOT = Path(__file__).resolve().parent.parent
ROBOT_SIDE = [
    "schemas",
    "runtime",
    "robot",
    "libs/camera_drivers",
    "services/gait",
    "services/servo_bridge",
    "services/robot_camera",
]
OPERATOR_ONLY = ["mediapipe", "onnxruntime", "cv2", "hyperpalm_tools", "mcap", "cryptography"]


@pytest.fixture(scope="module")
def slim_python(tmp_path_factory: pytest.TempPathFactory) -> Path:
    venv = tmp_path_factory.mktemp("slim") / "venv"
    uv = [sys.executable, "-m", "uv"]
    env = {**os.environ, "UV_LINK_MODE": "copy"}
    subprocess.run([*uv, "venv", "-q", "--python", sys.executable, str(venv)], check=True, env=env)
    python = venv / "bin" / "python"
    packages = [str(ROOT / p) for p in ROBOT_SIDE]
    subprocess.run(
        [*uv, "pip", "install", "-q", "--python", str(python), *packages],
        check=True,
        env=env,
        timeout=600,
    )
    return python


def test_robot_side_has_no_operator_packages(slim_python: Path) -> None:
    code = (
        "import importlib.util, sys\n"
        "import hyperpalm_gait.service, hyperpalm_servo_bridge.service, hyperpalm_robot\n"
        "import hyperpalm_robot_camera.service\n"
        f"bad = [m for m in {OPERATOR_ONLY!r} if importlib.util.find_spec(m)]\n"
        f"loaded = [m for m in sys.modules if m.split('.')[0] in {OPERATOR_ONLY!r}]\n"
        "assert not bad and not loaded, (bad, loaded)\n"
    )
    subprocess.run([str(slim_python), "-c", code], check=True, timeout=120)


def test_robot_side_starts_and_publishes(slim_python: Path) -> None:
    with loopback_router() as endpoint:
        bus = ZenohBus(peer_settings(endpoint))
        targets = bus.latest(keys.JOINT_TARGETS, wake=False)
        safety = bus.latest(keys.SAFETY_STATE, wake=False)
        env = {**peer_env(endpoint), "HYPERPALM_SERVO_BRIDGE_DRIVER": "dry-run"}
        procs = [
            subprocess.Popen(
                [str(slim_python), "-m", m],
                env=env,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.PIPE,
                text=True,
            )
            for m in ("hyperpalm_gait", "hyperpalm_servo_bridge")
        ]
        try:
            assert wait_for(lambda: targets.peek() is not None, timeout_s=30), "no joint targets"
            assert wait_for(lambda: safety.peek() is not None, timeout_s=30), "no safety state"
            assert all(p.poll() is None for p in procs)
        finally:
            for p in procs:
                p.terminate()
            codes = [p.wait(timeout=15) for p in procs]
            bus.close()
        assert codes == [0, 0], [p.stderr.read() if p.stderr else "" for p in procs]
