"""A replayed (or reordered, stale) e-stop reset must not clear an e-stop latched after it.

Found by the replay attack in test_malformed.py: any old EStopReset with confirm=True used to
clear the latch. No Zenoh here: the service on a MemoryBus, time passed in.
"""

from __future__ import annotations

from hyperpalm_runtime.bus import MemoryBus
from hyperpalm_schemas import EStop, EStopReset, Header, JointTargets, keys
from hyperpalm_servo_bridge.drivers.dry_run import DryRunDriver
from hyperpalm_servo_bridge.limits import sit_pose, stand_pose
from hyperpalm_servo_bridge.service import ServoBridgeService
from hyperpalm_servo_bridge.settings import ServoBridgeSettings

T0_NS = 1_700_000_000_000_000_000
TICK_NS = 10_000_000


def test_a_reset_older_than_the_latch_is_refused_a_fresh_one_is_not() -> None:
    bus = MemoryBus()
    svc = ServoBridgeService(
        bus, ServoBridgeSettings(), driver=DryRunDriver(initial_rad=sit_pose())
    )
    now = T0_NS
    seq = 0

    def header(stamp_ns: int) -> Header:
        nonlocal seq
        seq += 1
        return Header(source="operator", seq=seq, stamp_ns=stamp_ns)

    def run(ticks: int) -> None:
        nonlocal now
        for _ in range(ticks):
            q = list(stand_pose())
            bus.publish(
                keys.JOINT_TARGETS,
                JointTargets(header=header(now), positions_rad=q, commander="gait"),
            )
            svc.tick(now)
            now += TICK_NS

    run(10)
    old_reset = EStopReset(header=header(now), confirm=True, reason="recorded earlier")
    run(100)
    bus.publish(keys.ESTOP, EStop(header=header(now), reason="pressed"))
    run(10)
    assert bus.messages(keys.SAFETY_STATE)[-1].estopped
    bus.publish(keys.ESTOP_RESET, old_reset)  # replayed: stamped a second before the latch
    run(10)
    assert bus.messages(keys.SAFETY_STATE)[-1].estopped, "a replayed reset cleared the e-stop"
    latch = bus.messages(keys.SAFETY_STATE)[-1].latch_id
    fresh = EStopReset(header=header(now), confirm=True, reason="fresh", latch_id=latch)
    bus.publish(keys.ESTOP_RESET, fresh)
    run(2)
    assert not bus.messages(keys.SAFETY_STATE)[-1].estopped
