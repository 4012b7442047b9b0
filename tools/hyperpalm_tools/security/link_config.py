"""Zenoh configurations for the operator-robot link: mutual TLS, and access control on the robot.

The robot runs a router that listens on a TLS endpoint for the operator PC and on plain TCP
loopback for its own services. Its access control lets only the operator's certificate
publish control keys and receive the operator side's keys (hand camera, hand, modes); any
other certificate from the link CA may publish the e-stop and watch robot telemetry.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hyperpalm_runtime import manifest
from hyperpalm_schemas import keys

LINK_PORT = 7448
LOCAL_ROUTER = "tcp/127.0.0.1:7447"
ALL_MESSAGES = (
    "put",
    "delete",
    "declare_subscriber",
    "query",
    "reply",
    "declare_queryable",
    "liveliness_token",
    "liveliness_query",
    "declare_liveliness_subscriber",
)
CONTROL_TOPICS = (keys.BODY_COMMAND, keys.JOINT_TARGETS, keys.ESTOP_RESET, keys.PREVIEW_CONFIRM)
"""Streams/events that move or re-arm the robot (a preview confirm releases a held command);
only the operator identity may publish them."""


@dataclass(frozen=True)
class TlsFiles:
    """The CA certificate and one identity's certificate and key, as seen on the target host."""

    ca: Path
    cert: Path
    key: Path


def modes_keys(robot: str) -> str:
    """Every key under the modes chunk (state events and the mode query)."""
    chunk = keys.MODE_STATE.name.split("/")[0]
    return f"{keys.ROOT}/{keys.check_chunk(robot)}/{chunk}/**"


def control_keys(robot: str) -> list[str]:
    """Key expressions only the operator identity may publish to the robot."""
    return [t.key(robot) for t in CONTROL_TOPICS] + [modes_keys(robot)]


def robot_keys(robot: str) -> str:
    return f"{keys.ROOT}/{keys.check_chunk(robot)}/**"


def robot_services() -> tuple[str, ...]:
    """Names of the services that run on the robot, from the manifests installed here.

    The robot's access control names them, so a machine without the robot-side packages
    cannot write it: that is an error, never an ACL that hides the robot's health."""
    names = tuple(s.name for s in manifest.installed() if s.side == "robot")
    if not names:
        raise RuntimeError(
            "no robot-side service is installed here, so the robot's access control cannot "
            "name them: run this where the robot side is installed (e.g. `make install`)"
        )
    return names


def telemetry_keys(robot: str) -> list[str]:
    """What a link peer other than the operator may receive: the robot side's topics and the
    health of robot-side services; never the operator's camera, hand, modes or commands."""
    topics = [t.pattern(robot) for t in keys.TOPICS if t.side == "robot"]
    return topics + [keys.HEALTH.key(robot, service=s) for s in robot_services()]


def alive_keys(robot: str) -> list[str]:
    """Liveliness tokens a link peer other than the operator may see: robot-side services."""
    return [keys.alive_key(robot, s) for s in robot_services()]


def access_control(robot: str, operator_cn: str) -> dict[str, Any]:
    """The robot router's ACL. Deny by default; allow rules only, since deny beats allow."""
    rules = [
        # Loopback services on the robot and the operator identity are fully trusted.
        _rule("trusted", ALL_MESSAGES, ["ingress", "egress"], ["**"]),
        # Anyone with a link certificate may declare interest in the whole robot tree: a
        # declaration passes only if a rule's key expression includes it, so narrower rules
        # would refuse `hyperpalm/<robot>/**` outright. What flows back is filtered per key.
        # No queries: `modes/query` answers with the operator's mode state.
        _rule(
            "observe",
            ("declare_subscriber", "liveliness_query", "declare_liveliness_subscriber"),
            ["ingress"],
            [robot_keys(robot)],
        ),
        # What the robot sends out to a link peer other than the operator: robot telemetry
        # only, so the operator's hand camera and gestures never reach a watcher.
        _rule("telemetry", ("put", "delete"), ["egress"], telemetry_keys(robot)),
        _rule("alive", ("liveliness_token",), ["egress"], alive_keys(robot)),
        # Subscriber declarations, so the peer's e-stop publisher finds the servo bridge.
        _rule("routes", ("declare_subscriber",), ["egress"], [robot_keys(robot)]),
        _rule("estop", ("put",), ["ingress"], [keys.ESTOP.key(robot)]),
    ]
    subjects = [
        # plain TCP is only ever on loopback; a TLS link on lo (tests) is not "local"
        {"id": "local", "link_protocols": ["tcp"], "interfaces": ["lo"]},
        {"id": "operator", "cert_common_names": [operator_cn], "link_protocols": ["tls"]},
        {"id": "linked", "link_protocols": ["tls"]},
    ]
    # The operator's link matches "operator" and "linked"; zenoh allows a message when any
    # subject of the link allows it, so the narrow "linked" rules never limit the operator.
    policies = [
        {"id": "trusted", "rules": ["trusted"], "subjects": ["local", "operator"]},
        {
            "id": "linked",
            "rules": ["observe", "telemetry", "alive", "routes", "estop"],
            "subjects": ["linked"],
        },
    ]
    return {
        "enabled": True,
        "default_permission": "deny",
        "rules": rules,
        "subjects": subjects,
        "policies": policies,
    }


def _rule(
    rid: str, messages: tuple[str, ...], flows: list[str], exprs: list[str]
) -> dict[str, Any]:
    return {
        "id": rid,
        "permission": "allow",
        "messages": list(messages),
        "flows": flows,
        "key_exprs": exprs,
    }


def _base(mode: str) -> dict[str, Any]:
    return {"mode": mode, "scouting": {"multicast": {"enabled": False}}}


def robot_config(
    robot: str,
    tls: TlsFiles,
    operator_cn: str,
    link_listen: list[str],
    local_listen: list[str] | None = None,
) -> dict[str, Any]:
    """The robot's link router: TLS for the link, loopback TCP for local services, ACL."""
    conf = _base("router")
    conf["listen"] = {"endpoints": [*link_listen, *(local_listen or [LOCAL_ROUTER])]}
    conf["transport"] = {
        "link": {
            "tls": {
                "root_ca_certificate": str(tls.ca),
                "listen_certificate": str(tls.cert),
                "listen_private_key": str(tls.key),
                "enable_mtls": True,
            }
        }
    }
    conf["access_control"] = access_control(robot, operator_cn)
    return conf


def client_config(
    tls: TlsFiles,
    connect: list[str],
    mode: str = "router",
    local_listen: list[str] | None = None,
) -> dict[str, Any]:
    """A node that dials the robot over mutual TLS.

    ``mode="router"`` with ``local_listen`` is the operator PC's router (local services join it
    on loopback); ``mode="peer"`` without listeners is a single process on the link.
    """
    conf = _base(mode)
    conf["connect"] = {"endpoints": connect}
    if local_listen:
        conf["listen"] = {"endpoints": local_listen}
    conf["transport"] = {
        "link": {
            "tls": {
                "root_ca_certificate": str(tls.ca),
                "connect_certificate": str(tls.cert),
                "connect_private_key": str(tls.key),
                "enable_mtls": True,
                "verify_name_on_connect": True,
            }
        }
    }
    return conf


def tls_endpoint(host: str, port: int = LINK_PORT) -> str:
    """A zenoh TLS locator; IPv6 literals get brackets."""
    return f"tls/[{host}]:{port}" if ":" in host else f"tls/{host}:{port}"


def to_json5(conf: dict[str, Any], title: str) -> str:
    """JSON is valid JSON5; a header comment says what the file is for."""
    return f"// {title}\n// Generated by `hyperpalm certs` / `hyperpalm link-config`.\n" + (
        json.dumps(conf, indent=2) + "\n"
    )


def write_config(path: Path, conf: dict[str, Any], title: str) -> Path:
    path.write_text(to_json5(conf, title))
    return path
