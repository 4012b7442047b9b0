"""The command preview predicts with the gait's settings as the gait has them: those it started
with, and each one changed while it runs (a live parameter), learned over the bus; and what it
shows when the operator confirms is where the MuJoCo robot walked by that gait then goes.

Modes and the gait each sit on their own bus, as on the operator PC and the robot; what Zenoh
would carry between them is forwarded here: the gait's parameter answers and change notices to
modes, modes' body commands to the gait, re-timed to the sim's clock as ``hyperpalm replay``
re-times a recording.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
import pytest

from hyperpalm_gait.service import GaitService
from hyperpalm_gait.settings import GaitSettings
from hyperpalm_modes.service import ModesService
from hyperpalm_modes.settings import ModesSettings
from hyperpalm_modes.testing import L, Rig
from hyperpalm_runtime.bus import MemoryBus
from hyperpalm_runtime.params import ParamServer
from hyperpalm_runtime.testing import apply_set
from hyperpalm_schemas import (
    BodyCommand,
    CommandPreview,
    GestureLabel,
    Header,
    ParamReply,
    PreviewConfirm,
    keys,
)

FWD = (0.0, 0.0, 0.35)  # 15 cm towards the camera: modes asks for its 0.3 m/s
FWD2 = (0.0, 0.0, 0.32)  # 3 cm further: a hand that is not still (so only a confirm releases)


def modes_rig(bus: MemoryBus) -> Rig:
    s = ModesSettings(preview=True)
    rig = Rig(s, bus, ModesService(bus, s, probe_clock=False, preview_thread=False, ask_gait=False))
    rig.tick()
    rig.take()
    return rig


def live_set(server: ParamServer, name: str, value: object) -> ParamReply:
    """A set from the operator, as the gait's runner applies it at a tick boundary."""
    reply = apply_set(server, name, value)
    assert reply.ok, reply.error
    return reply


def end_speed(p: CommandPreview) -> float:
    """The path's forward speed over its last 0.3 s."""
    k = round(0.3 / p.dt_s)
    return (p.positions_m[-1][0] - p.positions_m[-1 - k][0]) / (k * p.dt_s)


def newest_preview(rig: Rig) -> CommandPreview:
    return rig.bus.messages(keys.PREVIEW)[-1]


def test_the_preview_uses_the_gaits_settings_from_start_and_each_live_change() -> None:
    bus = MemoryBus("hp1")  # one bus: the ask and the notice go through the real codec
    gait = GaitService(bus, GaitSettings(max_vx_mps=0.25))  # a config off the defaults
    server = ParamServer(gait)
    server.declare()
    rig = modes_rig(bus)
    assert rig.svc.gait.ask_once()  # what the modes service's thread does at start
    rig.engage()
    for i in range(20):
        rig.step(L.OPEN, pos=FWD if i % 2 else FWD2)
    shown = newest_preview(rig)
    assert shown.holding and shown.vx_mps == pytest.approx(0.3)  # modes' own limit
    assert end_speed(shown) == pytest.approx(0.25, abs=1e-3)  # the gait's, as it started

    live_set(server, "max_vx_mps", 0.1)
    live_set(server, "accel_mps2", 0.2)
    for i in range(10):
        rig.step(L.OPEN, pos=FWD if i % 2 else FWD2)
    slower = newest_preview(rig)
    assert end_speed(slower) == pytest.approx(0.1, abs=1e-3)
    # The ramp at 0.2 m/s² takes 0.5 s to reach 0.1 m/s: 0.1 * (1.5 - 0.25) = 0.125 m.
    assert slower.positions_m[-1][0] == pytest.approx(0.125, abs=0.01)
    assert "gait settings from the gait" in rig.svc.health()[1]


@pytest.mark.slow
def test_the_ghost_confirmed_after_a_live_change_is_where_the_sim_robot_goes() -> None:
    os.environ.setdefault("MUJOCO_GL", "egl")
    pytest.importorskip("mujoco")
    from hyperpalm_gait.prediction_check import ANGLE_DEG, POSITION_MM, path_gap
    from hyperpalm_gait.simloop import SimLoop
    from hyperpalm_robot.prediction import BodyPredictor

    loop = SimLoop()  # the robot: the gait (defaults) walking the MuJoCo model
    server = ParamServer(loop.service)
    server.declare()
    rig = modes_rig(MemoryBus("hp1"))  # the operator PC
    loop.bus.subscribe_raw(keys.PARAMS_CHANGED.pattern("hp1"), rig.bus.put_raw)
    loop.run(1.0, stop=True)
    seq = 0

    def frame(label: GestureLabel, pos: tuple[float, float, float] = (0.0, 0.0, 0.5)) -> None:
        """One camera frame into modes, then two modes ticks, each followed by two gait ticks
        of the sim under the command modes sent last."""
        nonlocal seq
        rig.send(label, pos=pos)
        for _ in range(2):
            rig.tick()
            cmds: list[BodyCommand] = rig.take()
            if cmds:
                seq += 1
                header = Header(source="modes", seq=seq, stamp_ns=loop.now_ns)
                loop.bus.publish(keys.BODY_COMMAND, cmds[-1].model_copy(update={"header": header}))
            loop.run(0.02)

    for label in (L.ONE, L.ONE, L.OPEN, L.OPEN):
        frame(label)
    # While the engagement is held, the operator slows the robot's walk and its ramp.
    live_set(server, "max_vx_mps", 0.15)
    live_set(server, "accel_mps2", 0.3)
    for i in range(20):
        frame(L.OPEN, FWD if i % 2 else FWD2)
    shown = newest_preview(rig)
    assert shown.holding and not loop.service.controller.walking
    assert end_speed(shown) == pytest.approx(0.15, abs=1e-3)

    p0, r0 = loop.sim.body_position(), loop.sim.body_rpy()
    start = len(loop.trace.t)
    confirm = PreviewConfirm(
        header=Header.make("console", 1), confirm=True, engagement=shown.engagement
    )
    rig.bus.publish(keys.PREVIEW_CONFIRM, confirm)
    for i in range(40):  # 1.6 s of the hand asking for the walk
        frame(L.OPEN, FWD if i % 2 else FWD2)
    assert not newest_preview(rig).holding and loop.service.controller.walking
    _, pos, rpy = loop.trace.arrays()
    every = round(shown.dt_s / loop.period_s)  # the sim's 10 ms ticks at the path's spacing
    pos, rpy = pos[start - 1 :: every], rpy[start - 1 :: every]
    path, path_rpy = np.array(shown.positions_m), np.array(shown.rpy_rad)
    gap = path_gap("confirmed ghost", path, path_rpy, pos, rpy, p0, r0)
    print(
        f"ghost vs sim after a live change: worst gap {gap.position_mm:.1f} mm, "
        f"{gap.angle_deg:.1f} deg over {gap.travel_mm:.0f} mm predicted"
    )
    assert gap.position_mm < POSITION_MM and gap.angle_deg < ANGLE_DEG
    # The path with the gait's defaults would have been well off: the live settings matter.
    stale = BodyPredictor().predict(np.array([0.3, 0.0, 0.0]), np.zeros(6), 1.5, shown.dt_s)
    off = path_gap("defaults", stale.position, stale.rpy, pos, rpy, p0, r0)
    print(f"the same with the gait's default settings: worst gap {off.position_mm:.1f} mm")
    assert off.position_mm > 2 * POSITION_MM


RELAXED: dict[str, Any] = {
    "max_age_s": 0.5,
    "max_origin_age_s": 0.6,
    "hand_lost_timeout_s": 1.0,
    "gesture_none_timeout_s": 1.0,
    "min_input_hz": 4.0,
    "max_latency_ms": 600.0,
    "pair_wait_s": 0.3,
}
"""The interlock's bounds opened up for a loaded machine: these tests are about the preview and
the bus, not this machine's speed."""


@pytest.mark.integration
def test_over_zenoh_the_preview_follows_a_gait_setting_changed_with_a_param_set() -> None:
    """The gait and modes in their runners on loopback Zenoh, a scripted hand driving modes:
    modes asks the gait for its settings at start, and a set from the operator's
    ``ParamClient`` (what ``hyperpalm param set gait max_vx_mps 0.1`` sends) changes the path."""
    import threading

    from hyperpalm_modes.testing import HandPlayer
    from hyperpalm_runtime.params import ParamClient
    from hyperpalm_runtime.service import ServiceRunner
    from hyperpalm_runtime.testing import loopback_router, peer_settings, wait_for
    from hyperpalm_runtime.zenoh_bus import ZenohBus

    with loopback_router() as endpoint:
        buses = [ZenohBus(peer_settings(endpoint)) for _ in range(3)]
        gait_bus, modes_bus, operator = buses
        gait = GaitService(gait_bus, GaitSettings(max_vx_mps=0.25))
        modes = ModesService(modes_bus, ModesSettings(preview=True, **RELAXED))
        runners = [ServiceRunner(gait), ServiceRunner(modes)]
        threads = [threading.Thread(target=r.run, daemon=True) for r in runners]
        previews = operator.events(keys.PREVIEW, maxlen=1000, wake=False)
        player = HandPlayer(operator)
        try:
            for t in threads:
                t.start()
            assert wait_for(lambda: operator.has_subscribers(keys.GESTURE.key("hp1")), 20)
            player.start()
            player.show(L.ONE)
            assert wait_for(lambda: modes.state.phase.value == "armed", 20), modes.state
            player.show(L.OPEN)
            assert wait_for(lambda: modes.state.phase.value == "active", 20), modes.state
            player.show(L.OPEN, FWD, wobble_m=0.03)

            def shows(speed: float) -> bool:
                held = [p for p in previews.drain() if p.holding and p.vx_mps > 0.29]
                return bool(held) and abs(end_speed(held[-1]) - speed) < 2e-3

            assert wait_for(lambda: shows(0.25), 30), "no held preview at the gait's 0.25 m/s"
            reply = ParamClient(operator, source="operator").set("gait", "max_vx_mps", 0.1, 10)
            assert reply is not None and reply.ok, reply
            assert wait_for(lambda: shows(0.1), 30), "the preview did not follow the live set"
            assert modes.state.phase.value == "active"  # still held: nothing moved meanwhile
        finally:
            player.stop()
            for r in runners:
                r.stop()
            for t in threads:
                t.join(5)
            for b in buses:
                b.close()
