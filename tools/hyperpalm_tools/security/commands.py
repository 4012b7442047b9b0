"""``hyperpalm certs`` and ``hyperpalm link-config``: make link identities and zenoh configs."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from hyperpalm_schemas import keys
from hyperpalm_tools.security.certs import DEFAULT_DAYS, common_name, write_cert_set
from hyperpalm_tools.security.link_config import (
    LINK_PORT,
    LOCAL_ROUTER,
    TlsFiles,
    client_config,
    robot_config,
    tls_endpoint,
    write_config,
)

ROLES = ("robot", "operator", "observer")
MOUNT_HELP = (
    "where the routers see this directory, written into the configs "
    "(/certs for the compose files; default: its real path here)"
)


def _tls(directory: Path, role: str, mount: Path | None = None) -> TlsFiles:
    """The files of ``role``, named where the process that reads them sees ``directory``:
    ``mount`` inside a container (``/certs`` in the compose files), else its real path."""
    d = mount or directory.resolve()
    return TlsFiles(ca=d / "ca.pem", cert=d / f"{role}.pem", key=d / f"{role}.key")


def link_config(
    role: str,
    directory: Path,
    robot_host: str,
    port: int = LINK_PORT,
    bind: str = "0.0.0.0",
    local_listen: list[str] | None = None,
    mount: Path | None = None,
) -> tuple[dict[str, Any], str]:
    """The zenoh config for ``role`` using the certificates in ``directory``, and a title.

    The robot id and the operator identity are read back from the certificates, so a
    directory copied to another machine yields matching files there.
    """
    tls = _tls(directory, role, mount)
    robot = common_name(directory / "robot.pem")
    if role == "robot":
        operator_cn = common_name(directory / "operator.pem")
        conf = robot_config(robot, tls, operator_cn, [tls_endpoint(bind, port)], local_listen)
        return conf, f"robot {robot}: link router; only {operator_cn!r} may send control keys"
    link = [tls_endpoint(robot_host, port)]
    if role == "operator":
        conf = client_config(tls, link, "router", local_listen or [LOCAL_ROUTER])
        return conf, f"operator PC router: local services on loopback, link to {robot}"
    conf = client_config(tls, link, "peer")
    return conf, f"a single process on the link to {robot} (HYPERPALM_ZENOH_CONFIG)"


def write_link_configs(
    directory: Path,
    robot_host: str,
    port: int = LINK_PORT,
    bind: str = "0.0.0.0",
    mount: Path | None = None,
) -> list[Path]:
    out = []
    for role in ROLES:
        conf, title = link_config(role, directory, robot_host, port, bind, mount=mount)
        out.append(write_config(directory / f"{role}.json5", conf, title))
    return out


def cmd_certs(args: argparse.Namespace) -> int:
    from hyperpalm_runtime.settings import RuntimeSettings

    directory = Path(args.dir)
    if args.robot is None:  # read here, not when the parser is built: `--help` always works
        args.robot = RuntimeSettings().robot
    try:
        keys.check_chunk(args.robot)  # the robot id is a key chunk as well as a common name
    except ValueError as exc:
        print(f"--robot: {exc}", file=sys.stderr)
        return 2
    if (directory / "ca.key").exists() and not args.force:
        print(
            f"{directory}/ca.key exists; use --force to make a new CA "
            "(every deployed certificate must then be replaced)",
            file=sys.stderr,
        )
        return 1
    hosts = args.robot_host or []
    certs = write_cert_set(directory, args.robot, args.operator, args.observer, hosts, args.days)
    mount = Path(args.mount) if args.mount else None
    files = write_link_configs(
        directory, hosts[0] if hosts else "localhost", args.port, args.bind, mount
    )
    print(f"CA and identities in {certs.directory}:")
    for ident in (certs.robot, certs.operator, certs.observer):
        print(f"  {ident.name:<12} {ident.cert.name} {ident.key.name}")
    print("zenoh configs: " + ", ".join(f.name for f in files))
    print("copy ca.pem robot.pem robot.key to the robot; keep ca.key offline")
    return 0


def cmd_link_config(args: argparse.Namespace) -> int:
    conf, title = link_config(
        args.role,
        Path(args.certs),
        args.robot_host,
        args.port,
        args.bind,
        args.local_listen,
        Path(args.mount) if args.mount else None,
    )
    out = Path(args.out) if args.out else Path(args.certs) / f"{args.role}.json5"
    write_config(out, conf, title)
    print(out)
    return 0


def add_parsers(sub: Any) -> None:
    """Register ``certs`` and ``link-config`` on the ``hyperpalm`` sub-parsers."""
    p = sub.add_parser("certs", help="make a link CA, identities and mutual-TLS zenoh configs")
    p.add_argument("dir")
    p.add_argument(
        "--robot",
        default=None,
        help="robot id, also the robot certificate's common name (default: HYPERPALM_ROBOT)",
    )
    p.add_argument("--operator", default="operator", help="operator identity (common name)")
    p.add_argument("--observer", default="observer", help="a third, watch-only identity")
    p.add_argument(
        "--robot-host",
        action="append",
        help="name or IP the operator dials (repeatable; goes into the SAN)",
    )
    p.add_argument("--port", type=int, default=LINK_PORT, help="TLS link port on the robot")
    p.add_argument("--bind", default="0.0.0.0", help="address the robot's TLS listener binds")
    p.add_argument("--days", type=int, default=DEFAULT_DAYS)
    p.add_argument("--force", action="store_true", help="replace an existing CA")
    p.add_argument("--mount", default=None, help=MOUNT_HELP)
    p.set_defaults(func=cmd_certs)

    p = sub.add_parser("link-config", help="write one side's zenoh config from a cert directory")
    p.add_argument("role", choices=ROLES)
    p.add_argument("--certs", required=True, help="directory with ca.pem and <role>.pem/.key")
    p.add_argument("--robot-host", default="localhost", help="name or IP the link dials")
    p.add_argument("--port", type=int, default=LINK_PORT)
    p.add_argument("--bind", default="0.0.0.0")
    p.add_argument(
        "--local-listen",
        nargs="+",
        default=None,
        help=f"loopback endpoints for local services (default {LOCAL_ROUTER})",
    )
    p.add_argument("--mount", default=None, help=MOUNT_HELP)
    p.add_argument("--out", default=None, help="output file (default <certs>/<role>.json5)")
    p.set_defaults(func=cmd_link_config)
