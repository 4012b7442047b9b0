"""A secure robot link on loopback, for tests and measurements: the robot's TLS router with
its access control, and a robot-side client that records what reaches the robot."""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import zenoh

from hyperpalm_runtime.settings import RuntimeSettings
from hyperpalm_runtime.testing import free_port, wait_for
from hyperpalm_runtime.zenoh_bus import ZenohBus
from hyperpalm_schemas import DecodeError, Header, Message, decode, keys
from hyperpalm_schemas.control import BodyCommand, ControlMode, ModePhase, ModeState
from hyperpalm_schemas.hand import GestureLabel
from hyperpalm_schemas.health import Health, HealthStatus
from hyperpalm_schemas.keys import Topic
from hyperpalm_schemas.robot import JOINT_NAMES, EStop, EStopReset, JointTargets
from hyperpalm_schemas.samples import examples
from hyperpalm_tools.security.certs import CertSet, write_cert_set
from hyperpalm_tools.security.commands import link_config
from hyperpalm_tools.security.link_config import tls_endpoint, write_config


@dataclass
class Received:
    """(key, header.source) of every well-formed message the robot side received."""

    robot: str
    items: list[tuple[str, str]] = field(default_factory=list)
    lock: threading.Lock = field(default_factory=threading.Lock)

    def record(self, key: str, payload: bytes) -> None:
        topic = keys.topic_for_key(self.robot, key)
        if topic is None:
            return
        try:
            source = decode(payload, topic.message).header.source
        except DecodeError:
            return
        with self.lock:
            self.items.append((key, source))

    def keys_from(self, source: str) -> set[str]:
        with self.lock:
            return {k for k, s in self.items if s == source}


@dataclass
class LoopbackLink:
    """A running robot link router on 127.0.0.1 and where to reach it."""

    robot: str
    certs: CertSet
    tls_port: int
    local_endpoint: str
    robot_side: ZenohBus
    received: Received
    config_dir: Path

    def write(self, name: str, conf: dict[str, Any]) -> Path:
        return write_config(self.config_dir / f"{name}.json5", conf, name)

    def peer_config(self, role: str) -> Path:
        """The generated config of ``role`` as a single peer process on the link."""
        conf, _ = link_config(role, self.certs.directory, "localhost", self.tls_port)
        if role == "operator":  # one process on the link rather than the PC's router
            conf = {**conf, "mode": "peer"}
            conf.pop("listen", None)
        return self.write(f"{role}-peer", conf)

    def tls_peer(self, name: str, ca: Path, cert: Path | None, key: Path | None) -> Path:
        """A peer config dialling the link with arbitrary (wrong or missing) TLS files."""
        tls: dict[str, Any] = {"root_ca_certificate": str(ca)}
        if cert is not None and key is not None:
            tls |= {
                "connect_certificate": str(cert),
                "connect_private_key": str(key),
                "enable_mtls": True,
            }
        conf = {
            "mode": "peer",
            "scouting": {"multicast": {"enabled": False}},
            "connect": {"endpoints": [tls_endpoint("localhost", self.tls_port)]},
            "transport": {"link": {"tls": tls}},
        }
        return self.write(name, conf)

    def open_bus(self, config_file: Path) -> ZenohBus:
        """A bus configured the way a service is with HYPERPALM_ZENOH_CONFIG."""
        return ZenohBus(RuntimeSettings(robot=self.robot, zenoh_config=config_file))


@contextlib.contextmanager
def secure_loopback(base: Path, robot: str = "hp1") -> Iterator[LoopbackLink]:
    """Fresh certificates in ``base``, the robot router from its generated robot.json5."""
    certs = write_cert_set(base / "certs", robot)
    tls_port, local_port = free_port(), free_port()
    local = f"tcp/127.0.0.1:{local_port}"
    conf, _ = link_config("robot", certs.directory, "localhost", tls_port, "127.0.0.1", [local])
    robot_file = write_config(base / "robot.json5", conf, "robot")
    router = zenoh.open(zenoh.Config.from_file(str(robot_file)))
    # a client, so it never listens: nothing can reach it except through the router
    robot_side = ZenohBus(RuntimeSettings(robot=robot, zenoh_mode="client", zenoh_connect=[local]))
    received = Received(robot)
    robot_side.subscribe_raw(f"{keys.ROOT}/{robot}/**", received.record)
    try:
        yield LoopbackLink(robot, certs, tls_port, local, robot_side, received, base)
    finally:
        robot_side.close()
        router.close()


def sample_message(topic: Topic[Any], source: str) -> Message:
    """A valid message on ``topic``, stamped (and for control keys, signed) with ``source``."""
    header = Header.make(source, 0)
    build: dict[Topic[Any], Callable[[], Message]] = {
        keys.BODY_COMMAND: lambda: BodyCommand(header=header, ttl_ms=300, vx_mps=0.3),
        keys.JOINT_TARGETS: lambda: JointTargets(
            header=header, positions_rad=[0.0] * len(JOINT_NAMES), commander=source
        ),
        keys.ESTOP_RESET: lambda: EStopReset(header=header, confirm=True, reason=source),
        keys.MODE_STATE: lambda: ModeState(
            header=header,
            mode=ControlMode.LINEAR,
            phase=ModePhase.ACTIVE,
            active=True,
            last_gesture=GestureLabel.OPEN,
        ),
        keys.ESTOP: lambda: EStop(header=header, reason=source),
        keys.HEALTH: lambda: Health(header=header, service=source, status=HealthStatus.OK),
    }
    if topic in build:
        return build[topic]()
    example = next(m for m in examples() if isinstance(m, topic.message))
    return example.model_copy(update={"header": header})


def send_routed(
    bus: ZenohBus, topics: tuple[Topic[Any], ...], source: str, route_s: float = 5.0
) -> None:
    """Publish each topic three times once this peer sees a subscriber for it.

    Waiting for the subscriber first means a message that does not arrive was dropped by
    the robot's access control, not lost while routes were still forming.
    """
    for topic in topics:
        key = topic.key(bus.robot)

        def routed(k: str = key) -> bool:
            return bus.has_subscribers(k)

        wait_for(routed, route_s)
        for _ in range(3):
            bus.publish(topic, sample_message(topic, source))
            time.sleep(0.02)
