"""The clutch with no bus at all: frames and safety states in, stops and drives out."""

from __future__ import annotations

from hyperpalm_modes.clutch import Clutch, Drive, Stop
from hyperpalm_modes.pairing import Frame
from hyperpalm_modes.settings import ModesSettings
from hyperpalm_modes.testing import T0, gesture_msg, pose_msg
from hyperpalm_schemas import GestureLabel, Header, ModePhase, SafetyLayer, SafetyState

L = GestureLabel
FRAME_NS = 40_000_000


def robot(stamp: int, layer: SafetyLayer) -> SafetyState:
    return SafetyState(
        header=Header(source="servo_bridge", seq=1, stamp_ns=stamp),
        estopped=layer is SafetyLayer.ESTOP,
        torque_enabled=layer is not SafetyLayer.ESTOP,
        layer=layer,
        lease_holder="gait",
    )


class Operator:
    def __init__(self) -> None:
        self.clutch, self.now, self.seq = Clutch(ModesSettings()), T0, 0

    def show(self, label: GestureLabel, z: float = 0.5) -> list[Stop | Drive]:
        self.seq += 1
        origin = self.now - 10_000_000
        g = gesture_msg(self.seq, label, self.now, origin)
        p = pose_msg(self.seq, self.now, origin, pos=(0.0, 0.0, z))
        self.clutch.interlock.frame(self.now, origin)
        out = [self.clutch.frame(Frame(g, p), self.now), self.clutch.tick(self.now, 0.04)]
        self.now += FRAME_NS
        return [o for o in out if o is not None]


def test_an_estop_stops_and_only_a_new_open_after_ready_drives_again() -> None:
    op = Operator()
    assert op.clutch.robot(op.now, robot(op.now, SafetyLayer.NONE)) is not None  # ready: a stop
    for label in (L.ONE, L.ONE, L.OPEN, L.OPEN):
        op.show(label)
    assert op.clutch.state.phase is ModePhase.ACTIVE
    assert any(isinstance(o, Drive) for o in op.show(L.OPEN, z=0.35))
    assert op.clutch.robot(op.now, robot(op.now, SafetyLayer.ESTOP)) is None
    out = op.show(L.OPEN, z=0.35)
    assert op.clutch.state.phase is ModePhase.ARMED and isinstance(out[-1], Stop)
    back = op.clutch.robot(op.now, robot(op.now, SafetyLayer.NONE))
    assert isinstance(back, Stop) and back.motion.vx_mps == 0.0 and back.motion.z_m == 0.0
    for _ in range(30):
        assert not any(isinstance(o, Drive) for o in op.show(L.OPEN, z=0.35))
    op.show(L.CLOSE)
    op.show(L.OPEN)
    op.show(L.OPEN)
    assert op.clutch.state.phase is ModePhase.ACTIVE
