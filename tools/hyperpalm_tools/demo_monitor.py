"""What ``hyperpalm demo`` prints: one status line a second, and a summary at the end."""

from __future__ import annotations

import threading
import time
from collections import Counter

from hyperpalm_runtime.bus import Bus
from hyperpalm_schemas import HandPose, keys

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


def _hand(p: HandPose | None) -> str:
    if p is None or not p.valid:
        return "hand=-"
    x, y, z = p.position_m
    return f"hand=({x:+.2f},{y:+.2f},{z:.2f})m q={p.quality:.2f}"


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
        for topic in WATCHED:
            bus.subscribe_raw(topic.pattern(bus.robot), self._count(topic.name))
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, args=(period_s,), daemon=True)
        self._thread.start()

    def _count(self, name: str):  # type: ignore[no-untyped-def]
        def on_raw(_key: str, _payload: bytes) -> None:
            self.counts[name] += 1

        return on_raw

    def _loop(self, period_s: float) -> None:
        while not self._stop.wait(period_s):
            print(self.status_line(), flush=True)

    def status_line(self) -> str:
        g, m, p, s = self._gesture.take(), self._mode.peek(), self._pose.peek(), self._safety.peek()
        if g is not None:
            self.gestures[str(g.label)] += 1
        if m is not None:
            self.modes[f"{m.mode}/{m.phase}"] += 1
        parts = [
            f"gesture={g.label if g else '-'}({g.confidence:.2f})" if g else "gesture=-",
            f"mode={m.mode}/{m.phase}" if m else "mode=-",
            *([f"cannot engage: {m.blocked}"] if m and m.blocked else []),
            _hand(p),
            f"safety={s.layer}{' ESTOP' if s.estopped else ''}" if s else "safety=-",
            "msgs=" + ",".join(f"{k.split('/')[-1]}:{v}" for k, v in sorted(self.counts.items())),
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
        return "\n".join(lines)

    def problems(self, dead: dict[str, int]) -> list[str]:
        """Stages that produced nothing, and services that died."""
        found = [f"{topic.name}: no messages" for topic in WATCHED if self.counts[topic.name] == 0]
        found += [f"service {n} exited with code {c}" for n, c in dead.items()]
        return found

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
        self.bus.close()
        time.sleep(0)
