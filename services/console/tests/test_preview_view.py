"""The console's side of the command preview on a MemoryBus: the path and ghost in the page
state, and the page's confirm and toggle commands."""

from __future__ import annotations

import numpy as np
import pytest

from hyperpalm_console.service import ConsoleService
from hyperpalm_console.settings import ConsoleSettings
from hyperpalm_robot.prediction import BodyPredictor
from hyperpalm_runtime import MemoryBus
from hyperpalm_schemas import CommandPreview, Header, PreviewConfirm, keys

T0 = 1_700_000_000 * 10**9
MS = 1_000_000


def preview(stamp_ns: int, holding: bool = True) -> CommandPreview:
    # A sidestep left with the body yawed: the path starts where the body's pose offset is.
    path = BodyPredictor().predict(
        np.array([0.0, 0.15, 0.0]), np.array([0.02, 0.0, 0.0, 0.0, 0.0, 0.2]), 1.0, 0.05
    )
    return CommandPreview(
        header=Header(source="modes", seq=1, stamp_ns=stamp_ns),
        preview=True,
        holding=holding,
        engagement=4,
        vy_mps=0.15,
        dt_s=0.05,
        positions_m=[(float(x), float(y), float(z)) for x, y, z in path.position],
        rpy_rad=[(float(r), float(p), float(y)) for r, p, y in path.rpy],
        joints_end_rad=[float(q) for q in path.joints_end],
    )


def test_the_path_and_ghost_are_drawn_from_the_body_now() -> None:
    bus = MemoryBus("hp1")
    svc = ConsoleService(bus, ConsoleSettings(), serve=False)
    bus.publish(keys.PREVIEW, preview(T0))
    svc.tick(T0 + 50 * MS)
    pv = svc.last_state["preview"]
    assert pv["holding"] and pv["engagement"] == 4 and pv["horizon_s"] == pytest.approx(1.0)
    assert pv["path"][0] == [0.0, 0.0, 0.0]
    assert pv["path"][-1][1] > 0.05  # sidestepped left
    ghost_fl = np.array(pv["ghost_chains"]["fl"])
    assert ghost_fl.shape == (4, 3)
    assert ghost_fl[0, 1] > 0.05 + 0.02  # the ghost's front-left hip moved left with the body
    assert len(pv["ghost_box"]) == 8


def test_an_old_preview_is_not_drawn() -> None:
    bus = MemoryBus("hp1")
    svc = ConsoleService(bus, ConsoleSettings(), serve=False)
    bus.publish(keys.PREVIEW, preview(T0))
    svc.tick(T0 + int((svc.settings.stale_s + 0.5) * 1e9))
    assert svc.last_state["preview"] is None


def test_confirm_names_the_engagement_and_bad_ones_are_refused() -> None:
    bus = MemoryBus("hp1")
    svc = ConsoleService(bus, ConsoleSettings(), serve=False)
    assert svc.handle_command({"type": "preview_confirm", "engagement": 4}) == {"ok": True}
    (sent,) = bus.messages(keys.PREVIEW_CONFIRM)
    assert isinstance(sent, PreviewConfirm) and sent.confirm and sent.engagement == 4
    for bad in (None, "4", True, -1, 1.5):
        reply = svc.handle_command({"type": "preview_confirm", "engagement": bad})
        assert not reply["ok"]
    assert len(bus.messages(keys.PREVIEW_CONFIRM)) == 1


def test_the_toggle_sets_modes_preview_and_nothing_else() -> None:
    bus = MemoryBus("hp1")
    svc = ConsoleService(bus, ConsoleSettings(), serve=False)
    assert svc.handle_command({"type": "preview_set", "on": True})["ok"]
    assert not svc.handle_command({"type": "preview_set", "on": "yes"})["ok"]
