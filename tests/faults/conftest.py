"""Fault-injection fixtures: one robot rig and one pipeline rig per module, rows collected."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))  # rig, proxy, scenarios: plain modules here

from rig import Commander, Rig, rig

ROBOT_ENV = {"HYPERPALM_SERVO_BRIDGE_DRIVER": "sim"}
PIPELINE_ENV = {
    "HYPERPALM_SERVO_BRIDGE_DRIVER": "sim",
    "HYPERPALM_CAMERA_DRIVER": "demo",
    # These tests inject faults, not a slow machine: on a loaded 2-core CI box the demo
    # pipeline can run under the interlock's 15 Hz / 150 ms, which would refuse every engage
    # (services/modes/tests/test_interlock.py covers that refusal itself).
    "HYPERPALM_MODES_MIN_INPUT_HZ": "4",
    "HYPERPALM_MODES_MAX_LATENCY_MS": "600",
}


@pytest.fixture(scope="module")
def robot_rig(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Rig, Commander]]:
    """Gait and bridge (sim) on the robot router; a scripted commander on the operator side."""
    pytest.importorskip("mujoco")
    pytest.importorskip("hyperpalm_gait")
    log = tmp_path_factory.mktemp("faults") / "robot.log"
    with rig(("gait", "servo_bridge"), ROBOT_ENV, log) as r:
        c = Commander(r.operator_bus)
        c.running.set()
        try:
            yield r, c
        finally:
            c.close()


@pytest.fixture(scope="module")
def pipeline_rig(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Rig]:
    """The demo pipeline: camera (demo) -> gesture -> pose -> modes -> gait -> bridge (sim)."""
    pytest.importorskip("mujoco")
    for name in ("hyperpalm_camera", "hyperpalm_gesture", "hyperpalm_pose", "hyperpalm_modes"):
        pytest.importorskip(name)
    log = tmp_path_factory.mktemp("faults") / "pipeline.log"
    services = ("camera", "gesture", "pose", "modes", "gait", "servo_bridge")
    with rig(services, PIPELINE_ENV, log) as r:
        yield r
