"""Scripted gesture/pose input for the modes service: on a MemoryBus with a fake clock, or on a
live bus on the wall clock."""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass
from typing import Any

from hyperpalm_modes.service import ModesService
from hyperpalm_modes.settings import ModesSettings
from hyperpalm_runtime.bus import Bus, MemoryBus
from hyperpalm_schemas import (
    BodyCommand,
    Gesture,
    GestureLabel,
    HandPose,
    Header,
    ModePhase,
    ModeState,
    SafetyLayer,
    SafetyState,
    keys,
    now_ns,
)
from hyperpalm_schemas.rotations import axis_angle_to_quat

T0 = 1_700_000_000_000_000_000
TICK_NS = 20_000_000
L = GestureLabel


def quat_axis(axis: tuple[float, float, float], deg: float) -> tuple[float, float, float, float]:
    """A unit quaternion (w, x, y, z) for a rotation of ``deg`` about a camera-frame axis."""
    w, x, y, z = (float(v) for v in axis_angle_to_quat(axis, math.radians(deg)))
    return (w, x, y, z)


def gesture_msg(
    seq: int, label: GestureLabel, stamp: int, origin: int, hand: bool = True
) -> Gesture:
    return Gesture(
        header=Header(source="gesture", seq=seq, stamp_ns=stamp, origin_stamp_ns=origin),
        frame_seq=seq,
        label=label,
        raw_label=label,
        confidence=0.9,
        hand_present=hand,
    )


def pose_msg(
    seq: int,
    stamp: int,
    origin: int,
    pos: tuple[float, float, float] = (0.0, 0.0, 0.5),
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0),
    quality: float = 0.9,
    valid: bool = True,
    has_depth: bool = True,
    track: int = 0,
) -> HandPose:
    return HandPose(
        header=Header(source="pose", seq=seq, stamp_ns=stamp, origin_stamp_ns=origin),
        frame_seq=seq,
        valid=valid,
        position_m=pos,
        quaternion_wxyz=quat,
        quality=quality,
        has_depth=has_depth,
        track=track,
    )


@dataclass
class Rig:
    """A service on a MemoryBus and a clock; frames are stamped at the clock unless aged."""

    settings: ModesSettings
    bus: MemoryBus
    svc: ModesService
    now: int = T0
    seq: int = 0
    seen: int = 0
    robot: SafetyLayer | None = SafetyLayer.NONE
    """What the servo bridge reports every 0.5 s, as on the robot (None: it is silent)."""
    _next_robot: int = 0

    @classmethod
    def make(cls, **overrides: Any) -> Rig:
        s = ModesSettings(**overrides)
        bus = MemoryBus("hp1")
        rig = cls(
            s, bus, ModesService(bus, s, probe_clock=False, preview_thread=False, ask_gait=False)
        )
        rig.tick()
        rig.take()
        return rig

    def report(self, layer: SafetyLayer | None) -> None:
        """The bridge reports ``layer`` from now on (at once, then every 0.5 s)."""
        self.robot, self._next_robot = layer, self.now

    def _bridge(self) -> None:
        if self.robot is None or self.now < self._next_robot:
            return
        self._next_robot = self.now + 500_000_000
        self.bus.publish(
            keys.SAFETY_STATE,
            SafetyState(
                header=Header(source="servo_bridge", seq=1, stamp_ns=self.now),
                estopped=self.robot is SafetyLayer.ESTOP,
                torque_enabled=self.robot not in (SafetyLayer.ESTOP, SafetyLayer.TORQUE_OFF),
                layer=self.robot,
                lease_holder="gait",
            ),
        )

    def send(
        self,
        label: GestureLabel,
        pos: tuple[float, float, float] = (0.0, 0.0, 0.5),
        quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0),
        quality: float = 0.9,
        hand: bool = True,
        pose: bool = True,
        age_ns: int = 0,
        origin_age_ns: int = 10_000_000,
        has_depth: bool = True,
        track: int = 0,
    ) -> int:
        """Publish one frame's gesture (and pose); returns its origin stamp."""
        self.seq += 1
        stamp = self.now - age_ns
        origin = stamp - origin_age_ns
        self.bus.publish(keys.GESTURE, gesture_msg(self.seq, label, stamp, origin, hand))
        if pose:
            msg = pose_msg(self.seq, stamp, origin, pos, quat, quality, hand, has_depth, track)
            self.bus.publish(keys.HAND_POSE, msg)
        return origin

    def tick(self, n: int = 1, dt_ns: int = TICK_NS) -> None:
        for _ in range(n):
            self._bridge()
            self.svc.tick(self.now)
            self.now += dt_ns

    def step(self, label: GestureLabel, ticks: int = 2, **kw: Any) -> None:
        """A frame every ``ticks`` ticks, then those ticks (30 fps is about 1.5 ticks)."""
        self.send(label, **kw)
        self.tick(ticks)

    def hold(self, label: GestureLabel, frames: int, **kw: Any) -> None:
        for _ in range(frames):
            self.step(label, **kw)

    def take(self) -> list[BodyCommand]:
        """Commands published since the last take."""
        cmds = self.bus.messages(keys.BODY_COMMAND)
        new, self.seen = cmds[self.seen :], len(cmds)
        return new

    def states(self) -> list[ModeState]:
        return self.bus.messages(keys.MODE_STATE)

    @property
    def phase(self) -> ModePhase:
        return self.svc.state.phase

    def engage(self, arm: GestureLabel = L.ONE, **kw: Any) -> None:
        """Arm with ``arm`` and engage with Open at the given pose."""
        self.hold(arm, self.settings.confirm_frames)
        self.hold(L.OPEN, self.settings.confirm_frames, **kw)
        assert self.phase is ModePhase.ACTIVE


def moving(cmd: BodyCommand) -> bool:
    return (not cmd.stop) or any(v != 0.0 for v in (cmd.vx_mps, cmd.vy_mps, cmd.yaw_rate_rps))


class HandPlayer:
    """A scripted operator on a live bus, on the wall clock: a camera frame's gesture and hand
    pose every ``period_s`` (stamped as if the pipeline took a few ms), and the servo bridge's
    ready report every 0.5 s. ``show`` changes what the hand does from the next frame;
    ``wobble_m`` moves it by that much towards the camera every other frame, so it is never
    still (only a confirm releases a preview)."""

    def __init__(self, bus: Bus, period_s: float = 0.04, lease_holder: str = "gait") -> None:
        self.bus, self.period_s, self.lease_holder = bus, period_s, lease_holder
        self._lock = threading.Lock()
        self._label, self._pos, self._wobble = L.NONE, (0.0, 0.0, 0.5), 0.0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="hand-player", daemon=True)
        self.frames = 0

    def start(self) -> HandPlayer:
        self._thread.start()
        return self

    def show(
        self,
        label: GestureLabel,
        pos: tuple[float, float, float] = (0.0, 0.0, 0.5),
        wobble_m: float = 0.0,
    ) -> None:
        with self._lock:
            self._label, self._pos, self._wobble = label, pos, wobble_m

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5)

    def _run(self) -> None:
        next_ready = 0.0
        while not self._stop.wait(self.period_s):
            with self._lock:
                label, (x, y, z), wobble = self._label, self._pos, self._wobble
            now = now_ns()
            if time.monotonic() >= next_ready:
                next_ready = time.monotonic() + 0.5
                self.bus.publish(
                    keys.SAFETY_STATE,
                    SafetyState(
                        header=Header.make("servo_bridge", self.frames),
                        estopped=False,
                        torque_enabled=True,
                        layer=SafetyLayer.NONE,
                        lease_holder=self.lease_holder,
                    ),
                )
            self.frames += 1
            seq, origin = self.frames, now - 12_000_000
            hand = label is not L.NONE
            z -= wobble * (seq % 2)
            self.bus.publish(keys.GESTURE, gesture_msg(seq, label, now - 6_000_000, origin, hand))
            self.bus.publish(
                keys.HAND_POSE, pose_msg(seq, now - 2_000_000, origin, (x, y, z), valid=hand)
            )
