"""The secure robot link on real Zenoh sessions: who can connect, and who can command."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
import zenoh

from hyperpalm_runtime.settings import RuntimeSettings
from hyperpalm_runtime.testing import free_port, wait_for
from hyperpalm_runtime.zenoh_bus import ZenohBus
from hyperpalm_schemas import Header, keys
from hyperpalm_schemas.keys import Topic
from hyperpalm_schemas.robot import (
    JOINT_NAMES,
    JointStates,
    SafetyLayer,
    SafetyState,
)
from hyperpalm_tools.launcher import port_open
from hyperpalm_tools.security.certs import write_cert_set
from hyperpalm_tools.security.commands import link_config
from hyperpalm_tools.security.link_config import CONTROL_TOPICS, write_config
from hyperpalm_tools.security.loopback import LoopbackLink as Link
from hyperpalm_tools.security.loopback import sample_message, send_routed

pytestmark = pytest.mark.integration
ROBOT = "hp1"
SETTLE_S = 0.5  # after the allowed e-stop arrived, time for anything sent earlier to land
ROUTE_S = 10.0
STARTUP_S = 30.0  # a fresh interpreter importing zenoh on a loaded 2-core machine


CONTROL = (*CONTROL_TOPICS, keys.MODE_STATE)


def send(bus: ZenohBus, topics: tuple[Topic[Any], ...], source: str) -> None:
    send_routed(bus, topics, source, ROUTE_S)


def test_operator_identity_can_publish_every_control_key(link: Link) -> None:
    bus = link.open_bus(link.peer_config("operator"))
    try:
        send(bus, (*CONTROL, keys.ESTOP), "op-all")
        wanted = {t.key(ROBOT) for t in (*CONTROL, keys.ESTOP)}
        assert wait_for(lambda: link.received.keys_from("op-all") >= wanted, ROUTE_S)
    finally:
        bus.close()


def test_observer_can_estop_but_cannot_command(link: Link) -> None:
    bus = link.open_bus(link.peer_config("observer"))
    try:
        send(bus, CONTROL, "observer")
        send(bus, (keys.ESTOP,), "observer")
        estop = keys.ESTOP.key(ROBOT)
        assert wait_for(lambda: estop in link.received.keys_from("observer"), ROUTE_S)
        time.sleep(SETTLE_S)
        assert link.received.keys_from("observer") == {estop}
    finally:
        bus.close()


def test_observer_receives_telemetry(link: Link) -> None:
    bus = link.open_bus(link.peer_config("observer"))
    got = bus.latest(keys.JOINT_STATES)
    try:
        key = keys.JOINT_STATES.key(ROBOT)
        assert wait_for(lambda: link.robot_side.has_subscribers(key), ROUTE_S)
        zeros = [0.0] * len(JOINT_NAMES)
        states = JointStates(
            header=Header.make("robot-side", 0),
            positions_rad=zeros,
            velocities_rps=zeros,
            efforts_nm=zeros,
            torque_enabled=False,
        )

        def arrived() -> bool:
            link.robot_side.publish(keys.JOINT_STATES, states)
            return got.take() is not None

        assert wait_for(arrived, ROUTE_S, period_s=0.1)
    finally:
        bus.close()


def _assert_locked_out(link: Link, config: Path, source: str) -> None:
    bus = link.open_bus(config)
    try:
        assert list(bus.session.info.routers_zid()) == []
        for topic in (*CONTROL, keys.ESTOP):
            bus.publish(topic, sample_message(topic, source))
        time.sleep(SETTLE_S)
        assert list(bus.session.info.routers_zid()) == []
        assert link.received.keys_from(source) == set()
    finally:
        bus.close()


def test_peer_without_certificate_cannot_connect(link: Link) -> None:
    config = link.tls_peer("nocert", link.certs.ca.cert, None, None)
    _assert_locked_out(link, config, "nocert")


def test_plain_tcp_to_the_link_port_cannot_connect(link: Link) -> None:
    config = link.write(
        "plaintcp",
        {
            "mode": "peer",
            "scouting": {"multicast": {"enabled": False}},
            "connect": {"endpoints": [f"tcp/127.0.0.1:{link.tls_port}"]},
        },
    )
    _assert_locked_out(link, config, "plaintcp")


@pytest.mark.parametrize("trust_real_ca", [True, False])
def test_operator_name_from_another_ca_cannot_connect(
    link: Link, tmp_path: Path, trust_real_ca: bool
) -> None:
    """An impostor whose certificate says "operator" but was signed by a different CA."""
    other = write_cert_set(tmp_path / "other", ROBOT)
    ca = link.certs.ca.cert if trust_real_ca else other.ca.cert
    config = link.tls_peer("impostor", ca, other.operator.cert, other.operator.key)
    _assert_locked_out(link, config, "impostor")


def test_router_command_runs_the_robot_config(link: Link, tmp_path: Path) -> None:
    """The robot's router as compose runs it (`python -m hyperpalm_runtime.router --config
    robot.json5`, the function `hyperpalm router` calls), as its own process, enforces the same
    rules."""
    tls_port, local_port = free_port(), free_port()
    local = f"tcp/127.0.0.1:{local_port}"
    conf, _ = link_config(
        "robot", link.certs.directory, "localhost", tls_port, "127.0.0.1", [local]
    )
    robot_file = write_config(tmp_path / "robot.json5", conf, "robot")
    cmd = [sys.executable, "-m", "hyperpalm_runtime.router", "--config", str(robot_file)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    robot_side = operator = observer = None
    try:
        up = wait_for(
            lambda: port_open("127.0.0.1", local_port) or proc.poll() is not None, STARTUP_S
        )
        assert up and proc.poll() is None, proc.stderr.read() if proc.stderr else b""
        robot_side = ZenohBus(
            RuntimeSettings(robot=ROBOT, zenoh_mode="client", zenoh_connect=[local])
        )
        got = robot_side.events(keys.BODY_COMMAND)
        peer_conf, _ = link_config("operator", link.certs.directory, "localhost", tls_port)
        peer_conf = {**peer_conf, "mode": "peer"}
        peer_conf.pop("listen")
        operator = link.open_bus(write_config(tmp_path / "op.json5", peer_conf, "op"))
        observer_conf = json.loads(json.dumps(peer_conf).replace("operator.", "observer."))
        observer = link.open_bus(write_config(tmp_path / "obs.json5", observer_conf, "obs"))
        send(observer, (keys.BODY_COMMAND,), "observer")
        send(operator, (keys.BODY_COMMAND,), "operator")
        assert wait_for(lambda: any(m.header.source == "operator" for m in got.drain()), ROUTE_S)
        time.sleep(SETTLE_S)
        assert all(m.header.source != "observer" for m in got.drain())
    finally:
        for bus in (robot_side, operator, observer):
            if bus is not None:
                bus.close()
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=10)


def test_operator_pc_router_carries_local_services_to_the_robot(link: Link, tmp_path: Path) -> None:
    """The generated operator.json5 as the PC's router: services on its loopback reach the
    robot with the operator's identity, and robot telemetry comes back."""
    pc_local = f"tcp/127.0.0.1:{free_port()}"
    conf, _ = link_config(
        "operator", link.certs.directory, "localhost", link.tls_port, local_listen=[pc_local]
    )
    pc_router = zenoh.open(
        zenoh.Config.from_file(str(write_config(tmp_path / "pc.json5", conf, "pc")))
    )
    service = ZenohBus(RuntimeSettings(robot=ROBOT, zenoh_connect=[pc_local]))
    try:
        telemetry = service.latest(keys.SAFETY_STATE)
        send(service, (*CONTROL, keys.ESTOP), "pc-service")
        wanted = {t.key(ROBOT) for t in (*CONTROL, keys.ESTOP)}
        assert wait_for(lambda: link.received.keys_from("pc-service") >= wanted, ROUTE_S)
        state = sample_safety_state()

        def arrived() -> bool:
            link.robot_side.publish(keys.SAFETY_STATE, state)
            return telemetry.take() is not None

        assert wait_for(arrived, ROUTE_S, period_s=0.1)
    finally:
        service.close()
        pc_router.close()


def sample_safety_state() -> SafetyState:
    return SafetyState(
        header=Header.make("robot-side", 0),
        estopped=True,
        torque_enabled=False,
        layer=SafetyLayer.ESTOP,
    )
