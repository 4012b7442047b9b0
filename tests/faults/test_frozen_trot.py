"""A commander lost mid-trot, in simulated time: the servo bridge's safety chain, as its
settings build it by default, takes over the MuJoCo robot at every phase of the trot.

Frozen with two feet in the air, a robot holding the last command stands on one diagonal and
tips (15° and a 108° fall in this sweep of eight phases). The
default hold settles every joint to the stance fast enough that the swing feet land first.
Deterministic: the sim and the chain run on one simulated clock, so load cannot change it.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco")
pytest.importorskip("hyperpalm_gait")

from hyperpalm_gait.settings import GaitSettings
from hyperpalm_gait.simloop import SimLoop
from hyperpalm_schemas import keys
from hyperpalm_servo_bridge.factory import safety_config
from hyperpalm_servo_bridge.limits import robot_limits
from hyperpalm_servo_bridge.safety import Phase, SafetyChain
from hyperpalm_servo_bridge.settings import ServoBridgeSettings

pytestmark = pytest.mark.slow
PERIOD_S = 0.01
MAX_TILT_DEG = 10.0


def freeze_mid_trot(walk_s: float, bridge: ServoBridgeSettings) -> tuple[float, Phase]:
    """The gait walks the sim at 0.15 m/s through the chain (start-up ramp, then following)
    for ``walk_s``, then stops ticking: the chain alone drives the sim for 5 s more (hold, sit,
    torque off). Returns the largest roll or pitch after the loss, and the final phase."""
    loop = SimLoop(GaitSettings(commander="gait"))
    targets = loop.bus.latest(keys.JOINT_TARGETS)
    chain = SafetyChain(safety_config(bridge, robot_limits()))
    sim, tilt = loop.sim, 0.0
    ramp_s = bridge.startup_ramp_s
    for tick in range(round((ramp_s + walk_s + 5.0) / PERIOD_S)):
        now = loop.now_ns / 1e9
        if tick * PERIOD_S < ramp_s + walk_s:
            loop.command(vx_mps=0.15 if tick * PERIOD_S > ramp_s else 0.0, stop=False)
            loop.publish_body_state()
            loop.service.tick(loop.now_ns)
            msg = targets.take()
            if msg is not None:
                chain.offer(now, msg)
        elif tilt == 0.0:
            assert chain.phase == Phase.ACTIVE  # it was following the gait when it was lost
            tilt = 1e-9
        cmd = chain.step(now, sim.joint_positions())
        if cmd.torque and cmd.positions is not None:
            sim.set_targets(cmd.positions)
        else:
            sim.set_torque(False)
        sim.advance(PERIOD_S)
        loop.now_ns += round(PERIOD_S * 1e9)
        if tilt > 0.0:
            tilt = max(tilt, float(np.max(np.abs(np.degrees(sim.body_rpy()[:2])))))
    return tilt, chain.phase


@pytest.mark.parametrize("phase_ms", range(0, 600, 80))
def test_a_trot_frozen_at_any_phase_puts_its_feet_down_before_it_tips(phase_ms: int) -> None:
    # The defaults, but for the stamp check: the gait stamps with the wall clock, the sim runs on
    # its own (faster) one.
    bridge = ServoBridgeSettings(driver="sim", max_target_age_ms=0)
    tilt, final = freeze_mid_trot(3.0 + phase_ms / 1e3, bridge)
    assert final == Phase.OFF  # held, sat down, torque off
    assert tilt < MAX_TILT_DEG, f"tilted {tilt:.1f}° frozen {phase_ms} ms into the cycle"
