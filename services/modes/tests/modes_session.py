"""A scripted operator session as a recording: build it, write it with the runtime's MCAP
recorder, replay it into a service, and check the commands that come out.

Regenerate the committed fixture with ``python services/modes/tests/modes_session.py``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hyperpalm_modes.service import ModesService
from hyperpalm_modes.settings import ModesSettings
from hyperpalm_runtime.bus import MemoryBus
from hyperpalm_schemas import (
    BodyCommand,
    ControlMode,
    Gesture,
    GestureLabel,
    HandPose,
    Header,
    ModePhase,
    ModeState,
    SafetyLayer,
    SafetyState,
    encode,
    keys,
)
from hyperpalm_schemas.rotations import axis_angle_to_quat, quat_multiply
from hyperpalm_tools.mcap_io import McapRecorder, Recorded, RecordOptions, read_recording

FIXTURE = Path(__file__).parent / "data" / "session.mcap"
T0 = 1_765_000_000_000_000_000
FRAME_NS = 33_333_333
L = GestureLabel
Quat = tuple[float, float, float, float]


def _quat(axis: tuple[float, float, float], deg: float) -> Quat:
    return _tuple(axis_angle_to_quat(axis, math.radians(deg)))


def _mul(a: Quat, b: Quat) -> Quat:
    return _tuple(quat_multiply(a, b))


def _tuple(q: np.ndarray) -> Quat:
    w, x, y, z = (float(v) for v in q)
    return (w, x, y, z)


def _lerp(a: float, b: float, t0: float, t1: float, t: float) -> float:
    return a + (b - a) * min(1.0, max(0.0, (t - t0) / (t1 - t0)))


def script(t: float) -> tuple[GestureLabel, bool, tuple[float, float, float], Quat]:
    """The operator at ``t`` s: gesture, hand seen, position (camera frame) and orientation.

    Roll is about the camera's -z (robot x), yaw about the camera's -y (robot up).
    """
    ident: Quat = (1.0, 0.0, 0.0, 0.0)
    if t < 0.5:
        return L.NONE, False, (0.0, 0.0, 0.5), ident
    if t < 0.9:
        return L.ONE, True, (0.0, 0.0, 0.5), ident
    if t < 2.4:  # engage, push 15 cm towards the camera, then lift 6 cm
        pos = (0.0, _lerp(0.0, -0.06, 2.0, 2.3, t), _lerp(0.5, 0.35, 1.3, 1.8, t))
        return L.OPEN, True, pos, ident
    if t < 2.8:
        return L.CLOSE, True, (0.0, -0.06, 0.35), ident
    if t < 3.2:
        return L.TWO, True, (0.1, 0.05, 0.6), ident
    if t < 4.3:  # engage somewhere else, roll 25° and yaw 70° left
        roll = _quat((0.0, 0.0, -1.0), _lerp(0.0, 25.0, 3.5, 3.8, t))
        yaw = _quat((0.0, -1.0, 0.0), _lerp(0.0, 70.0, 3.6, 4.0, t))
        return L.OPEN, True, (0.1, 0.05, 0.6), _mul(yaw, roll)
    return L.NONE, False, (0.1, 0.05, 0.6), ident  # the hand leaves the camera


DURATION_S = 5.6
CLOSE_SEQ = next(i for i in range(200) if script(i * FRAME_NS / 1e9)[0] is L.CLOSE)
"""The first Close frame: the stop it causes carries its capture stamp."""


def build_session() -> list[Recorded]:
    """Gesture 5 ms and pose 8 ms after each 30 fps capture, as the pipeline would send them."""
    out: list[Recorded] = []
    seq = 0
    while seq * FRAME_NS < DURATION_S * 1e9:
        cap = T0 + seq * FRAME_NS
        label, seen, pos, quat = script(seq * FRAME_NS / 1e9)
        g = Gesture(
            header=Header(source="gesture", seq=seq, stamp_ns=cap + 5_000_000, origin_stamp_ns=cap),
            frame_seq=seq,
            label=label,
            raw_label=label,
            confidence=0.95 if seen else 0.0,
            hand_present=seen,
        )
        p = HandPose(
            header=Header(source="pose", seq=seq, stamp_ns=cap + 8_000_000, origin_stamp_ns=cap),
            frame_seq=seq,
            valid=seen,
            position_m=pos,
            quaternion_wxyz=quat,
            quality=0.9 if seen else 0.0,
            has_depth=True,
        )
        out.append(Recorded(keys.GESTURE.key("hp1"), g.header.stamp_ns, encode(g)))
        out.append(Recorded(keys.HAND_POSE.key("hp1"), p.header.stamp_ns, encode(p)))
        if seq % 15 == 0:  # the servo bridge's heartbeat: the robot is ready throughout
            out.append(_robot_ready(seq // 15, cap + 1_000_000))
        seq += 1
    return sorted(out, key=lambda m: m.log_time_ns)


def _robot_ready(seq: int, stamp_ns: int) -> Recorded:
    state = SafetyState(
        header=Header(source="servo_bridge", seq=seq, stamp_ns=stamp_ns),
        estopped=False,
        torque_enabled=True,
        layer=SafetyLayer.NONE,
        lease_holder="gait",
    )
    return Recorded(keys.SAFETY_STATE.key("hp1"), stamp_ns, encode(state))


def write_fixture(path: Path = FIXTURE) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as f:
        rec = McapRecorder(f, RecordOptions(raw=True, json_channels=False, foxglove=False))
        for m in build_session():
            rec.write(m.key, m.payload, m.log_time_ns)
        rec.finish()


@dataclass
class Replay:
    commands: list[tuple[int, BodyCommand]]
    """(tick time relative to the session start, command)."""
    states: list[ModeState]


def replay_memory(settings: ModesSettings | None = None, tick_ns: int = 20_000_000) -> Replay:
    """The committed recording through a ModesService on a MemoryBus, ticked at 50 Hz."""
    messages = list(read_recording(FIXTURE))
    bus = MemoryBus("hp1")
    svc = ModesService(bus, settings or ModesSettings(), probe_clock=False)
    seen = 0
    out: list[tuple[int, BodyCommand]] = []
    i, now = 0, T0
    while now < T0 + int((DURATION_S + 0.5) * 1e9):
        while i < len(messages) and messages[i].log_time_ns <= now:
            bus.put_raw(messages[i].key, messages[i].payload)
            i += 1
        svc.tick(now)
        cmds = bus.messages(keys.BODY_COMMAND)
        out += [(now - T0, c) for c in cmds[seen:]]
        seen = len(cmds)
        now += tick_ns
    return Replay(out, bus.messages(keys.MODE_STATE))


def segments(commands: list[BodyCommand]) -> list[str]:
    """The command stream as runs: 'hold' (stop) and 'drive' (active)."""
    runs: list[str] = []
    for c in commands:
        kind = "hold" if c.stop else "drive"
        if not runs or runs[-1] != kind:
            runs.append(kind)
    return runs


def check(replay: Replay, near: Callable[[float, float], bool], shift_ns: int = 0) -> None:
    """The expected command sequence of the session; ``near`` compares values.

    ``shift_ns``: how far the replay moved the recorded stamps.
    """
    cmds = [c for _, c in replay.commands]
    assert segments(cmds) == ["hold", "drive", "hold", "drive", "hold"], (
        segments(cmds),
        [s.reason for s in replay.states],
    )
    phases = [(s.phase, s.mode) for s in replay.states]
    changes = [p for i, p in enumerate(phases) if i == 0 or p != phases[i - 1]]
    lin, ang = ControlMode.LINEAR, ControlMode.ANGULAR
    assert changes == [
        (ModePhase.IDLE, ControlMode.NONE),
        (ModePhase.ARMED, lin),
        (ModePhase.ACTIVE, lin),
        (ModePhase.ARMED, lin),
        (ModePhase.ARMED, ang),
        (ModePhase.ACTIVE, ang),
        (ModePhase.ARMED, ang),
    ]
    first_drive = [i for i, c in enumerate(cmds) if not c.stop and (i == 0 or cmds[i - 1].stop)]
    a, b = first_drive
    stop1 = next(i for i in range(a, len(cmds)) if cmds[i].stop)
    stop2 = next(i for i in range(b, len(cmds)) if cmds[i].stop)
    linear, angular = cmds[a:stop1], cmds[b:stop2]
    s = ModesSettings()
    # Linear: walk forward at the cap, sideways not at all, body lifted by the hand's 6 cm.
    assert (linear[0].vx_mps, linear[0].z_m) == (0.0, 0.0)
    assert near(max(c.vx_mps for c in linear), s.vx_max), [round(c.vx_mps, 3) for c in linear]
    assert all(c.vy_mps == 0.0 and c.roll_rad == 0.0 and c.yaw_rate_rps == 0.0 for c in linear)
    lift = s.z_gain * (0.06 - s.z_dead_m)
    assert near(linear[-1].z_m, lift)
    assert cmds[stop1].z_m == linear[-1].z_m and cmds[stop1].vx_mps == 0.0
    # That stop is the Close frame's own doing, and nothing drove after it.
    close_origin = T0 + CLOSE_SEQ * FRAME_NS + shift_ns
    assert cmds[stop1].header.origin_stamp_ns == close_origin
    assert all(c.header.origin_stamp_ns < close_origin for c in linear)
    # Angular: engages where the linear left the body (no jump), rolls, yaws to the limit, turns.
    assert angular[0].z_m == linear[-1].z_m and angular[0].roll_rad == 0.0
    assert all(c.vx_mps == 0.0 for c in angular)
    assert near(
        max(c.roll_rad for c in angular), s.roll_gain * (math.radians(25) - s.roll_dead_rad)
    )
    assert near(max(c.yaw_rad for c in angular), s.yaw_max)
    assert near(max(c.yaw_rate_rps for c in angular), s.turn_max)
    held = cmds[stop2]
    assert held.yaw_rate_rps == 0.0 and near(held.yaw_rad, s.yaw_max)
    assert held.z_m == linear[-1].z_m and held.roll_rad == angular[-1].roll_rad
    assert "hand_lost" in replay.states[-1].reason


if __name__ == "__main__":
    write_fixture()
    print(f"wrote {FIXTURE} ({FIXTURE.stat().st_size} bytes)")
