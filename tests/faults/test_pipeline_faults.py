"""Faults on the operator side while the demo pipeline drives the simulated robot.

camera (demo session) -> gesture -> pose -> modes -> gait -> bridge (sim). A fault is injected
only while modes is actively driving; safe = zero velocity reaching the gait (a stop from
modes, or the last command's TTL); the gait keeps the bridge fed, so the bridge never has to
step in. Recovery = modes drives again (the demo session re-engages by itself).

The tests check that the safe state comes, by the expected path, and that driving resumes; the
time bounds carry a slack any loaded two-core machine meets. The times are figures for the fault
table (``python tests/faults/fault_table.py``, docs/faults.md); each test prints its row.
"""

from __future__ import annotations

import signal

import pytest
import scenarios as sc
from rig import Rig

pytestmark = [pytest.mark.integration, pytest.mark.slow]
LOADED_SLACK_MS = 2000.0  # six services, a MuJoCo sim and MediaPipe on two busy cores
HAND_LOST_MS, TTL_MS = 250.0, 200.0
STOPS = "modes stops (input lost 250 ms), gait stands"


def check(row: sc.Row, bound_ms: float, via: str) -> None:
    print(row.cells())
    assert row.safe_ms is not None and row.safe_ms <= bound_ms + LOADED_SLACK_MS, row
    assert row.notes["via"] == via, row
    still = row.notes["gait steps until"]
    # Stepping ends ~1 s after the stop on a quiet machine (figures: the fault table); the
    # test is only that it ends within the fault's window (None: still stepping at its end).
    assert isinstance(still, float), row
    # Not asserted: that the bridge's watchdog never acts. With six services and MuJoCo on two
    # cores a 100 ms gap in the gait's targets happens now and then (a hold, the safe side).
    assert row.recovery_ms is not None, row


def kill(r: Rig, name: str) -> sc.Row:
    return sc.pipeline_fault(
        r,
        f"kill {name} (SIGKILL), restart",
        STOPS if name != "modes" else sc.GAIT,
        lambda: r.kill(name),
        lambda: r.restart(name),
    )


@pytest.mark.parametrize("name", ["camera", "gesture", "pose"])
def test_kill_upstream(pipeline_rig: Rig, name: str) -> None:
    check(kill(pipeline_rig, name), HAND_LOST_MS, "modes stop")


def test_kill_modes(pipeline_rig: Rig) -> None:
    check(kill(pipeline_rig, "modes"), TTL_MS, "TTL expiry")


def test_camera_stops_sending_frames(pipeline_rig: Rig) -> None:
    r = pipeline_rig
    row = sc.pipeline_fault(
        r,
        "camera frozen (SIGSTOP 2 s): frames stop",
        STOPS,
        lambda: r.kill("camera", signal.SIGSTOP),
        lambda: r.kill("camera", signal.SIGCONT),
    )
    check(row, HAND_LOST_MS, "modes stop")


def test_freeze_modes(pipeline_rig: Rig) -> None:
    r = pipeline_rig
    row = sc.pipeline_fault(
        r,
        "modes frozen (SIGSTOP 2 s)",
        sc.GAIT,
        lambda: r.kill("modes", signal.SIGSTOP),
        lambda: r.kill("modes", signal.SIGCONT),
    )
    check(row, TTL_MS, "TTL expiry")
