"""The fault rig: an operator router and a robot router joined through a LinkProxy, the services
as processes on their side's router (Zenoh clients), and recorders on both sides.

    operator services, commander --> router O --[LinkProxy]--> router R <-- gait, servo_bridge

This is the deployed topology of docs/security.md (one router per machine, only the routers
cross the network), in plain TCP on loopback: the proxy stands in for the network.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from proxy import LinkProxy

from hyperpalm_runtime.router import PRIORITY as ROUTER_PRIORITY
from hyperpalm_runtime.settings import RuntimeSettings
from hyperpalm_runtime.testing import free_port, wait_for
from hyperpalm_runtime.zenoh_bus import RECONNECT_RETRY, ZenohBus
from hyperpalm_schemas import (
    BodyCommand,
    DecodeError,
    Header,
    Message,
    SafetyState,
    decode,
    keys,
)
from hyperpalm_tools.launcher import Launcher, by_name, port_open

ROBOT = "hp1"
OPERATOR_SIDE = ("camera", "gesture", "pose", "modes")
ROBOT_SIDE = ("gait", "servo_bridge")


class Recorder:
    """Every well-formed message on the watched topics, with its local receive time (ns)."""

    def __init__(self, bus: ZenohBus, topics: tuple[keys.Topic[Message], ...]) -> None:
        self.lock = threading.Lock()
        self.items: dict[str, list[tuple[int, Any]]] = {t.name: [] for t in topics}
        self.raw_count: dict[str, int] = {t.name: 0 for t in topics}
        for topic in topics:
            bus.subscribe_raw(topic.pattern(ROBOT), self._on(topic))

    def _on(self, topic: keys.Topic[Message]):  # type: ignore[no-untyped-def]
        def handler(_key: str, payload: bytes) -> None:
            t = time.time_ns()
            try:
                msg = decode(payload, topic.message)
            except DecodeError:
                return
            with self.lock:
                self.items[topic.name].append((t, msg))
                self.raw_count[topic.name] += 1

        return handler

    def since(self, topic: keys.Topic[Message], t0_ns: int) -> list[tuple[int, Any]]:
        with self.lock:
            return [(t, m) for t, m in self.items[topic.name] if t >= t0_ns]

    def last(self, topic: keys.Topic[Message]) -> tuple[int, Any] | None:
        with self.lock:
            rows = self.items[topic.name]
            return rows[-1] if rows else None

    def trim(self, keep_s: float = 30.0) -> None:
        """Forget old rows (long runs): keep the last ``keep_s`` seconds of each topic."""
        cut = time.time_ns() - int(keep_s * 1e9)
        with self.lock:
            for name, rows in self.items.items():
                self.items[name] = [r for r in rows if r[0] >= cut]


class Commander:
    """Stands in for the modes service: BodyCommands at 50 Hz, TTL 200 ms (the modes defaults),
    behind the same interlock: stops while the robot is not ready, and after any interruption
    (e-stop, torque off, sit, ramp) stops for ``reengage_s`` once it is ready again, as an
    operator re-opening the hand would, before driving again."""

    def __init__(
        self, bus: ZenohBus, vx_mps: float = 0.15, ttl_ms: int = 200, reengage_s: float = 0.3
    ) -> None:
        self.bus, self.vx, self.ttl_ms, self.reengage_s = bus, vx_mps, ttl_ms, reengage_s
        self.stop_cmd = False
        self.running = threading.Event()
        self._quit = threading.Event()
        self.seq = 0
        self._lock = threading.Lock()
        self._state: SafetyState | None = None
        self._state_at = 0.0
        self._ready_since: float | None = None
        self.reengaged = 0
        """How many times it waited for the robot to be ready again and re-engaged."""
        bus.subscribe_raw(keys.SAFETY_STATE.pattern(ROBOT), self._on_state)
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self._thread.start()

    def _on_state(self, _key: str, payload: bytes) -> None:
        try:
            state = decode(payload, SafetyState)
        except DecodeError:
            return
        with self._lock:
            self._state, self._state_at = state, time.monotonic()
            # As modes: a watchdog hold alone does not stop driving; an interruption, or a gait
            # that waits for a stop (it disarmed on something this side missed), does.
            if state.interrupted or not state.commander_armed:
                self._ready_since = None
            elif state.ready and self._ready_since is None:
                self._ready_since = time.monotonic()
                self.reengaged += 1

    def may_drive(self) -> bool:
        with self._lock:
            fresh = time.monotonic() - self._state_at < 2.0
            since = self._ready_since
        return fresh and since is not None and time.monotonic() - since >= self.reengage_s

    def _loop(self) -> None:
        while not self._quit.wait(0.02):
            if self.running.is_set():
                self.seq += 1
                stop = self.stop_cmd or not self.may_drive()
                cmd = BodyCommand(
                    header=Header.make("fault-commander", self.seq),
                    ttl_ms=self.ttl_ms,
                    stop=stop,
                    vx_mps=0.0 if stop else self.vx,
                )
                self.bus.publish(keys.BODY_COMMAND, cmd)

    def close(self) -> None:
        self._quit.set()
        self._thread.join(2)


def router_file(directory: Path, name: str, listen: int, connect: list[str]) -> Path:
    conf: dict[str, Any] = {
        "mode": "router",
        "listen": {"endpoints": [f"tcp/127.0.0.1:{listen}"]},
        # Gossip would let the routers find each other's real port and bypass the proxy.
        "scouting": {"multicast": {"enabled": False}, "gossip": {"enabled": False}},
    }
    if connect:
        conf["connect"] = {"endpoints": connect, "retry": RECONNECT_RETRY}
    path = directory / f"{name}.json5"
    path.write_text(json.dumps(conf))
    return path


class Rig:
    """Routers, proxy, services and recorders; every fault is a method or a launcher call."""

    def __init__(self, services: tuple[str, ...], env: dict[str, str], log: Path) -> None:
        self.dir = Path(tempfile.mkdtemp(prefix="hp-faults-"))
        self.robot_port, self.operator_port = free_port(), free_port()
        self.proxy = LinkProxy(self.robot_port)
        self.log = log.open("a")
        base = {
            **os.environ,
            **env,
            "HYPERPALM_ROBOT": ROBOT,
            "HYPERPALM_ZENOH_MODE": "client",
            "HYPERPALM_LOG_LEVEL": "WARNING",
            "HYPERPALM_SERVO_BRIDGE_CAMERA_HZ": "0",
            "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
        }
        self.env = {
            "robot": base | {"HYPERPALM_ZENOH_CONNECT": json.dumps([self.robot_endpoint])},
            "operator": base | {"HYPERPALM_ZENOH_CONNECT": json.dumps([self.operator_endpoint])},
        }
        # The bridge also listens on its own port, so a tap can watch its safety state even
        # while the robot router is down.
        self.bridge_port = free_port()
        self.env["bridge"] = self.env["robot"] | {
            "HYPERPALM_ZENOH_MODE": "peer",
            "HYPERPALM_ZENOH_LISTEN": json.dumps([f"tcp/127.0.0.1:{self.bridge_port}"]),
        }
        self.launchers = {side: Launcher(e, out=self.log) for side, e in self.env.items()}
        self.services = services
        self.start_router("robot")
        self.start_router("operator")
        self.robot_bus = self._bus(self.robot_endpoint)
        self.operator_bus = self._bus(self.operator_endpoint)
        self.robot = Recorder(
            self.robot_bus,
            (keys.JOINT_TARGETS, keys.BODY_STATE, keys.BODY_COMMAND, keys.HEALTH),
        )
        self.bridge_bus: ZenohBus | None = None
        self._safety: Recorder | None = None
        self.operator = Recorder(
            self.operator_bus, (keys.BODY_COMMAND, keys.MODE_STATE, keys.HAND_POSE, keys.HEALTH)
        )
        for name in services:
            self.start(name)
        if "servo_bridge" in services:
            assert wait_for(lambda: port_open("127.0.0.1", self.bridge_port), timeout_s=90), (
                f"servo bridge never listened; dead {self.dead()}"
            )
            self.bridge_bus = self._bus(f"tcp/127.0.0.1:{self.bridge_port}")
            self._safety = Recorder(self.bridge_bus, (keys.SAFETY_STATE,))

    @property
    def safety(self) -> Recorder:
        """SAFETY_STATE straight from the bridge's own port (not through the robot router)."""
        assert self._safety is not None, "no servo_bridge in this rig"
        return self._safety

    @property
    def robot_endpoint(self) -> str:
        return f"tcp/127.0.0.1:{self.robot_port}"

    @property
    def operator_endpoint(self) -> str:
        return f"tcp/127.0.0.1:{self.operator_port}"

    def _bus(self, endpoint: str) -> ZenohBus:
        return ZenohBus(RuntimeSettings(robot=ROBOT, zenoh_mode="client", zenoh_connect=[endpoint]))

    # --- processes -------------------------------------------------------------------------

    def start_router(self, side: str) -> None:
        if side == "robot":
            path = router_file(self.dir, "robot", self.robot_port, [])
        else:
            path = router_file(self.dir, "operator", self.operator_port, [self.proxy.endpoint])
        # the command each machine's router runs in the compose files
        argv = [sys.executable, "-m", "hyperpalm_runtime.router", "--config", str(path)]
        argv += ["--realtime", str(ROUTER_PRIORITY)]
        self.launchers[side].start(f"router_{side}", argv)
        port = self.robot_port if side == "robot" else self.operator_port
        assert wait_for(lambda: port_open("127.0.0.1", port), timeout_s=20), f"{side} router"

    def proc(self, name: str) -> subprocess.Popen[str]:
        for launcher in self.launchers.values():
            if name in launcher.procs:
                return launcher.procs[name]
        raise KeyError(name)

    def start(self, name: str) -> None:
        side = "bridge" if name == "servo_bridge" else "robot" if name in ROBOT_SIDE else "operator"
        self.launchers[side].start_service(by_name()[name])

    def kill(self, name: str, sig: int = signal.SIGKILL) -> int:
        """Signal a service or router (``router_robot``); returns the wall time (ns) it was sent."""
        proc = self.proc(name)
        t = time.time_ns()
        os.killpg(proc.pid, sig)
        if sig in (signal.SIGKILL, signal.SIGTERM):
            proc.wait(10)
        return t

    def restart(self, name: str) -> None:
        if name.startswith("router_"):
            self.start_router(name.removeprefix("router_"))
        else:
            self.start(name)

    def dead(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for launcher in self.launchers.values():
            out |= launcher.dead()
        return out

    def health_from(self, name: str, since_ns: int) -> bool:
        return any(
            h.service == name and h.header.stamp_ns > since_ns
            for _, h in self.robot.since(keys.HEALTH, since_ns)
        )

    def close(self) -> None:
        for bus in (self.bridge_bus, self.robot_bus, self.operator_bus):
            with contextlib.suppress(Exception):
                if bus is not None:
                    bus.close()
        for side in ("operator", "robot", "bridge"):
            self.launchers[side].stop()
        self.proxy.close()
        self.log.close()


@contextlib.contextmanager
def rig(services: tuple[str, ...], env: dict[str, str], log: Path) -> Iterator[Rig]:
    r = Rig(services, env, log)
    try:
        yield r
    finally:
        r.close()
