"""Kill the commander while the robot walks: the bridge must hold, then sit, within the set times.

Real processes on a loopback Zenoh router (see bench/fault_injection.py). The test is the
order (hold after its setting, then sit after its setting, then torque off) and a slow sit; the
upper time bounds are only what a loaded two-core machine always meets. The measured numbers
are figures, printed by the bench (``python services/servo_bridge/bench/fault_injection.py``)
and in the README.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

pytestmark = [pytest.mark.integration, pytest.mark.slow]
LOADED_SLACK_MS = 2000.0


def bench() -> ModuleType:
    path = Path(__file__).parents[1] / "bench" / "fault_injection.py"
    spec = importlib.util.spec_from_file_location("fault_injection", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["fault_injection"] = module
    spec.loader.exec_module(module)
    return module


def check(r: Any, sit_speed_bound: float) -> None:
    print(r)
    assert r.hold_setting_ms < r.hold_after_ms <= r.hold_setting_ms + LOADED_SLACK_MS
    assert r.sit_setting_ms < r.sit_after_ms <= r.sit_setting_ms + LOADED_SLACK_MS
    assert r.hold_after_ms < r.sit_after_ms
    assert r.torque_off_after_ms > r.sit_after_ms + 300.0  # sit, settle, then torque off
    assert r.sit_max_speed_rps < sit_speed_bound  # slowly: 0.5 rad/s set; rate limit 7 rad/s


def test_scripted_commander_killed_dry_run() -> None:
    check(bench().run(driver="dry-run", scripted=True, walk_s=1.0), sit_speed_bound=0.8)


def test_gait_killed_while_walking_in_the_sim() -> None:
    pytest.importorskip("mujoco")
    pytest.importorskip("hyperpalm_gait")
    r = bench().run(driver="sim", scripted=False, walk_s=3.0)
    check(r, sit_speed_bound=3.0)  # measured in the sim: servo tracking transients on top
    # Not asserted: that it never tips. Frozen mid-trot on two legs it sometimes does (README).
    assert r.walked_m > 0.1
