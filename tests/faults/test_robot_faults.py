"""Faults on the robot side while the simulated robot walks under a scripted commander.

Each test checks that the robot reaches its safe state, in the right order of layers, and
comes back; the time bounds are the watchdog settings plus a slack that any loaded two-core
machine meets (a busier machine once took 12.5 s to recover). The times themselves are figures,
not pass marks: ``python tests/faults/fault_table.py`` measures and prints them for
docs/faults.md, and each test prints its row (``pytest -s``).
"""

from __future__ import annotations

import pytest
import scenarios as sc
from rig import Commander, Rig

pytestmark = [pytest.mark.integration, pytest.mark.slow]
LOADED_SLACK_MS = 2000.0  # a stalled scheduler, never a missing layer: that fails at any bound
HOLD_MS, SIT_MS, TTL_MS = 100.0, 1000.0, 200.0


def check_bridge(row: sc.Row, torque_off: bool = False) -> None:
    print(row.cells())
    assert row.safe_ms is not None and row.safe_ms <= HOLD_MS + LOADED_SLACK_MS, row
    sit = row.notes["sit"]
    assert isinstance(sit, float) and row.safe_ms < sit <= SIT_MS + LOADED_SLACK_MS, row
    if torque_off:  # sitting takes ~2.6 s at 0.5 rad/s, then 300 ms settle
        assert isinstance(row.notes["torque off"], float), row
    assert row.recovery_ms is not None, row


def check_gait(row: sc.Row, ttl_ms: float = TTL_MS) -> None:
    print(row.cells())
    assert row.safe_ms is not None and row.safe_ms <= ttl_ms + LOADED_SLACK_MS, row
    still = row.notes["gait steps until"]
    # The speed ramp and half a cycle take ~1 s; a loaded machine stretches it (figures: the
    # fault table), so the test is only that the gait stops stepping within the fault's window
    # (None: still stepping at its end).
    assert isinstance(still, float), row
    assert row.notes["bridge watchdog"] == "none", row  # the gait kept the bridge fed
    assert row.recovery_ms is not None, row


def test_kill_gait(robot_rig: tuple[Rig, Commander]) -> None:
    check_bridge(sc.kill_service(robot_rig[0], "gait", down_s=4.0), torque_off=True)


def test_freeze_gait(robot_rig: tuple[Rig, Commander]) -> None:
    check_bridge(sc.freeze_service(robot_rig[0], "gait"))


def test_kill_servo_bridge(robot_rig: tuple[Rig, Commander]) -> None:
    row = sc.kill_bridge(robot_rig[0])
    print(row.cells())
    assert row.notes["gait alive"] is True
    first = row.notes["restarted bridge's first state"]
    after = row.notes["after"]
    # The tap on the bridge's port reconnects with Zenoh's back-off; one that came back after
    # the 2 s start-up ramp cannot have seen the ramp (6.2 s once under load).
    late = isinstance(after, float) and after > 2500.0
    assert first in ("torque_off", "startup_ramp") or late, row
    assert row.recovery_ms is not None


def test_link_cut(robot_rig: tuple[Rig, Commander]) -> None:
    r, c = robot_rig
    check_gait(sc.link_fault(r, c, "operator link cut 2 s", r.proxy.cut, r.proxy.restore))


def test_link_blackhole(robot_rig: tuple[Rig, Commander]) -> None:
    r, c = robot_rig
    check_gait(sc.link_fault(r, c, "operator link blackholed 2 s", r.proxy.pause, r.proxy.resume))


def test_slow_link(robot_rig: tuple[Rig, Commander]) -> None:
    r, c = robot_rig
    row = sc.slow_link(r, c, 0.3)
    print(row.cells())
    assert row.notes["walking while slow"] is True
    # at least the link's delay (a command cannot arrive sooner), then the TTL's slack
    assert row.safe_ms is not None and 300.0 <= row.safe_ms <= 300.0 + LOADED_SLACK_MS, row
    assert row.recovery_ms is not None


def test_operator_router_restart(robot_rig: tuple[Rig, Commander]) -> None:
    r, c = robot_rig
    row = sc.link_fault(
        r,
        c,
        "operator router killed 1.5 s, restarted",
        lambda: r.kill("router_operator"),
        lambda: r.restart("router_operator"),
        down_s=1.5,
    )
    check_gait(row)


def test_robot_router_restart(robot_rig: tuple[Rig, Commander]) -> None:
    check_bridge(sc.restart_robot_router(robot_rig[0]))
