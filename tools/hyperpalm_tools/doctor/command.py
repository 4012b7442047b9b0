"""Running every check in order and printing the report (``hyperpalm doctor``)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hyperpalm_tools.doctor import Finding, fail, warn


def _guard(check: str, run: Callable[[], Finding | list[Finding]]) -> list[Finding]:
    """A check that crashes is reported as its own FAIL; the others still run."""
    try:
        result = run()
    except Exception as exc:
        return [fail(check, f"the check itself failed: {type(exc).__name__}: {exc}")]
    return result if isinstance(result, list) else [result]


def run_checks(args: argparse.Namespace) -> list[Finding]:
    from hyperpalm_runtime.settings import RuntimeSettings
    from hyperpalm_tools.doctor import certs, devices, install, link, plugins, system

    found: list[Finding] = []
    found += _guard("packages", install.check_packages)
    found += _guard("configuration", install.check_configuration)
    drivers = devices.camera_drivers()
    found += _guard("realsense", lambda: devices.check_realsense(drivers))
    found += _guard("libusb", lambda: devices.check_libusb(drivers))
    found += _guard("video devices", lambda: devices.check_video_devices(drivers))
    try:
        settings: RuntimeSettings | None = RuntimeSettings()
    except ValueError:
        settings = None  # the configuration check has said why
    if settings is None:
        found.append(warn("router", "not checked: the runtime settings are invalid"))
    else:
        try:
            routers, reached = link.check_routers(settings, args.timeout)
        except Exception as exc:
            routers, reached = [fail("router", f"the check itself failed: {exc}")], 0
        found += routers
        if args.no_clock:
            found.append(warn("clock", "not measured (--no-clock)"))
        elif not reached:
            found.append(warn("clock", "not measured: no router to reach the robot through"))
        else:
            from hyperpalm_runtime.zenoh_bus import ZenohBus

            limit = link.max_clock_offset_ms()
            found += _guard("clock", lambda: link.check_clock(lambda: ZenohBus(settings), limit))
    found += _guard("certificates", lambda: certs.check_certificates(_tls_files(args, settings)))
    robot_name = settings.robot if settings is not None else "hp1"
    found += plugins.run_plugins(robot_name, args.calibration)
    found += _guard("realtime", system.check_realtime)
    found += _guard("shared memory", system.check_shared_memory)
    return found


def _tls_files(args: argparse.Namespace, settings: Any) -> dict[str, list[Path]] | None:
    from hyperpalm_tools.doctor import certs

    if args.certs is not None:
        return certs.tls_files_in_dir(Path(args.certs))
    config = settings.zenoh_config if settings is not None else None
    return certs.tls_files_in_config(Path(config)) if config else None


def cmd_doctor(args: argparse.Namespace) -> int:
    found = run_checks(args)
    for finding in found:
        print(finding.line(), flush=True)
    fails = sum(f.status == "FAIL" for f in found)
    warns = sum(f.status == "warn" for f in found)
    print(f"{fails} to fix, {warns} warnings", file=sys.stderr)
    return 1 if fails else 0


def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "doctor",
        help="check this installation (packages, devices, link, clock, certificates, "
        "calibration, real-time, shared memory) and say what to fix",
    )
    p.add_argument(
        "--certs",
        default=None,
        help="a `hyperpalm certs` directory to check (default: the TLS files "
        "HYPERPALM_ZENOH_CONFIG names)",
    )
    p.add_argument(
        "--calibration",
        type=Path,
        default=None,
        help="a servo calibration file (default: the servo bridge's)",
    )
    p.add_argument("--timeout", type=float, default=1.0, help="per router connect (s)")
    p.add_argument("--no-clock", action="store_true", help="skip the clock query to the robot")
    p.set_defaults(func=cmd_doctor)
