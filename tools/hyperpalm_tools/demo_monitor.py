"""What ``hyperpalm demo`` prints: one status line a second, and a summary at the end."""

from __future__ import annotations

import math
import threading
import time
from collections import Counter

from hyperpalm_runtime.bus import Bus
from hyperpalm_schemas import BodyState, HandPose, SafetyLayer, SafetyState, keys
from hyperpalm_tools.demo_check import ModeCheck, pose_of

WATCHED = (
    keys.LANDMARKS,
    keys.GESTURE,
    keys.HAND_POSE,
    keys.MODE_STATE,
    keys.BODY_COMMAND,
    keys.JOINT_TARGETS,
    keys.JOINT_STATES,
    keys.SAFETY_STATE,
)
LABELS = {
    keys.LANDMARKS.name: "landmarks",
    keys.GESTURE.name: "gesture",
    keys.HAND_POSE.name: "pose",
    keys.MODE_STATE.name: "mode",
    keys.BODY_COMMAND.name: "cmd",
    keys.JOINT_TARGETS.name: "targets",
    keys.JOINT_STATES.name: "joints",
    keys.SAFETY_STATE.name: "safety",
}
"""Short names for the status line's message counts, one per key."""
SAFETY_WORDS = {
    SafetyLayer.NONE: "ok",
    SafetyLayer.CLAMP: "ok (clamping)",
    SafetyLayer.RATE_LIMIT: "ok (rate-limiting)",
    SafetyLayer.REJECT: "rejecting targets",
    SafetyLayer.LEASE: "refusing a second commander",
    SafetyLayer.WATCHDOG_HOLD: "holding (no targets)",
    SafetyLayer.WATCHDOG_SIT: "sitting (no targets)",
    SafetyLayer.STARTUP_RAMP: "standing up",
    SafetyLayer.TORQUE_OFF: "torque off",
    SafetyLayer.ESTOP: "E-STOPPED",
}
SAMPLE_PERIOD_S = 0.05


def _hand(p: HandPose | None) -> str:
    if p is None or not p.valid:
        return "hand=-"
    x, y, z = p.position_m
    return f"hand=({x:+.2f},{y:+.2f},{z:.2f})m q={p.quality:.2f}"


def safety_word(s: SafetyState | None) -> str:
    """The bridge's state as a word: what the robot is doing about safety right now."""
    if s is None:
        return "safety=-"
    if s.estopped:
        return "safety=E-STOPPED"
    if not s.torque_enabled and s.layer is SafetyLayer.NONE:
        return "safety=torque off"
    return f"safety={SAFETY_WORDS[s.layer]}"


def robot_line(b: BodyState | None) -> str:
    """The simulated robot as measured: horizontal speed, height and attitude."""
    if b is None:
        return "robot=-"
    roll, pitch, yaw = b.euler_deg
    attitude = f"rpy=({roll:+.0f},{pitch:+.0f},{yaw:+.0f})°"
    if not b.position_measured:
        return f"robot {attitude}" + (" FALLEN" if b.fallen else "")
    vx, vy, _ = b.velocity_mps
    speed = f"{math.hypot(vx, vy):.2f}m/s" if b.velocity_measured else "-"
    fallen = " FALLEN" if b.fallen else ""
    return f"robot v={speed} h={b.position_m[2]:.3f}m {attitude}{fallen}"


class DemoMonitor:
    """Counts messages per stage and remembers the latest gesture, mode and pose."""

    def __init__(self, bus: Bus, period_s: float = 1.0) -> None:
        self.bus = bus
        self.counts: Counter[str] = Counter()
        self.gestures: Counter[str] = Counter()
        self.modes: Counter[str] = Counter()
        self._gesture = bus.latest(keys.GESTURE, wake=False)
        self._mode = bus.latest(keys.MODE_STATE, wake=False)
        self._pose = bus.latest(keys.HAND_POSE, wake=False)
        self._safety = bus.latest(keys.SAFETY_STATE, wake=False)
        self._body = bus.latest(keys.BODY_STATE, wake=False)
        self._mode_events = bus.events(keys.MODE_STATE, wake=False)
        self.check = ModeCheck()
        self._check_lock = threading.Lock()
        for topic in WATCHED:
            bus.subscribe_raw(topic.pattern(bus.robot), self._count(topic.name))
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, args=(period_s,), daemon=True)
        self._thread.start()
        self._sampler = threading.Thread(target=self._sample_loop, daemon=True)
        self._sampler.start()

    def _count(self, name: str):  # type: ignore[no-untyped-def]
        def on_raw(_key: str, _payload: bytes) -> None:
            self.counts[name] += 1

        return on_raw

    def _loop(self, period_s: float) -> None:
        while not self._stop.wait(period_s):
            print(self.status_line(), flush=True)

    def _sample_loop(self) -> None:
        """Feeds the mode check: every mode state, and the body pose at 20 Hz."""
        while not self._stop.wait(SAMPLE_PERIOD_S):
            self.sample()

    def sample(self) -> None:
        with self._check_lock:
            for m in self._mode_events.drain():
                self.check.mode(m.header.stamp_ns / 1e9, m)
            b = self._body.take()
            if b is not None:
                self.check.body(pose_of(b.header.stamp_ns / 1e9, b))

    def passed(self) -> bool:
        """Every stage produced output and every mode showed (what ``--check`` asks)."""
        with self._check_lock:
            shown = self.check.passed()
        return shown and not self.problems({})

    def status_line(self) -> str:
        g, m, p = self._gesture.take(), self._mode.peek(), self._pose.peek()
        s, b = self._safety.peek(), self._body.peek()
        if g is not None:
            self.gestures[str(g.label)] += 1
        if m is not None:
            self.modes[f"{m.mode}/{m.phase}"] += 1
        parts = [
            f"gesture={g.label if g else '-'}({g.confidence:.2f})" if g else "gesture=-",
            f"mode={m.mode}/{m.phase}" if m else "mode=-",
            *([f"cannot engage: {m.blocked}"] if m and m.blocked else []),
            _hand(p),
            robot_line(b),
            safety_word(s),
            "msgs=" + ",".join(f"{LABELS[t.name]}:{self.counts[t.name]}" for t in WATCHED),
        ]
        return "[demo] " + "  ".join(parts)

    def summary(self) -> str:
        lines = ["demo summary:"]
        for topic in WATCHED:
            lines.append(f"  {topic.name:<22} {self.counts[topic.name]:>6} messages")
        lines.append(
            "  gestures seen: " + ", ".join(f"{k}×{v}" for k, v in self.gestures.most_common())
        )
        lines.append(
            "  modes seen:    " + ", ".join(f"{k}×{v}" for k, v in self.modes.most_common())
        )
        with self._check_lock:
            lines.append("  each mode engaged, moved the robot its way, and a Close stopped it:")
            lines += self.check.summary()
        return "\n".join(lines)

    def problems(self, dead: dict[str, int], modes: bool = False) -> list[str]:
        """Stages that produced nothing, services that died and, with ``modes``, the modes
        that did not show."""
        found = [f"{topic.name}: no messages" for topic in WATCHED if self.counts[topic.name] == 0]
        found += [f"service {n} exited with code {c}" for n, c in dead.items()]
        if modes:
            with self._check_lock:
                found += self.check.problems()
        return found

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
        self._sampler.join(timeout=2)
        self.bus.close()
        time.sleep(0)
