"""A short soak (60 s) of the whole pipeline; the full ten minutes: soak.py (docs/faults.md)."""

from __future__ import annotations

import pytest
import soak

pytestmark = [pytest.mark.integration, pytest.mark.slow]


def test_short_soak_no_lost_safety_messages_no_growth() -> None:
    pytest.importorskip("mujoco")
    for name in ("hyperpalm_camera", "hyperpalm_gesture", "hyperpalm_pose", "hyperpalm_modes"):
        pytest.importorskip(name)
    # One e-stop at 40 s: after a reset the robot drives only on the demo hand's next fresh
    # Open, so the demo loop (50 s, an engagement every ~17 s) needs time to drive before it.
    out = soak.run(duration_s=60.0, estop_period_s=40.0)
    assert out["dead"] == {}
    estop = out["estop"]
    assert isinstance(estop, dict) and estop["sent"] >= 1
    assert estop["latched"] == estop["sent"] and estop["reset_cleared"] == estop["sent"], estop
    bridge = out["bridge_messages"]
    assert isinstance(bridge, dict) and bridge["received"] > 1000
    # One seq counter spans all the bridge's keys. Safety state goes out as an event (never
    # dropped under congestion; every e-stop above latched); joint and body states are
    # latest-value streams that Zenoh may drop when congested, a newer one following 10 ms later:
    # 30 of 12,218 (0.25 %) with a busy process beside CI, so 1 % is the bound here.
    assert bridge["missing_seq"] <= bridge["received"] // 100, bridge
    rss = out["rss"]
    assert isinstance(rss, dict) and set(rss) == set(soak.SERVICES)
    for name, r in rss.items():  # a minute is too short for a slope; a leak of 50 MB is not
        assert r["last_mb"] - r["first_mb"] < 50.0, (name, r)
    # The backlog check reads camera -> hand pose, which every frame reaches whether or not
    # modes drives (after an e-stop it waits for the demo hand's next Open).
    lat = out["pose_latency_ms"]
    assert isinstance(lat, dict) and lat["samples"] > 100, lat
    assert lat["last_window_median"] < lat["first_window_median"] + 500.0, lat  # no backlog
    assert isinstance(out["modes_active_commands"], int) and out["modes_active_commands"] > 0
