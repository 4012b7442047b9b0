"""The link: routers reachable at the configured endpoints, and the clock offset to the robot."""

from __future__ import annotations

import ipaddress
import socket
import time
from collections.abc import Callable

from hyperpalm_runtime.bus import Bus
from hyperpalm_runtime.clock import ClockSample, probe_clock
from hyperpalm_runtime.settings import RuntimeSettings
from hyperpalm_runtime.zenoh_bus import connect_endpoints, zenoh_config
from hyperpalm_tools.doctor import Finding, fail, ok, warn

DEFAULT_MAX_OFFSET_MS = 100.0
"""The modes service's default ``max_clock_offset_ms``, when it is not installed here."""


def _host_port(endpoint: str) -> tuple[str, str, int] | None:
    """``tcp/10.0.0.2:7447`` -> ("tcp", "10.0.0.2", 7447); None for what TCP cannot dial."""
    proto, _, rest = endpoint.partition("/")
    address = rest.split("#")[0].split("?")[0]
    host, _, port = address.rpartition(":")
    if proto not in ("tcp", "tls", "quic", "ws") or not port.isdigit():
        return None
    return proto, host.strip("[]"), int(port)


def _loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def check_routers(settings: RuntimeSettings, timeout_s: float = 1.0) -> tuple[list[Finding], int]:
    """A TCP connect (with a timeout) to each endpoint the settings dial, and how many
    answered; a plain TCP link off this machine is a warn (the PC-robot link should be the
    mutual TLS from `hyperpalm certs`)."""
    endpoints = connect_endpoints(zenoh_config(settings))
    if not endpoints:
        return [ok("router", f"nothing to dial (zenoh mode {settings.zenoh_mode})")], 0
    found: list[Finding] = []
    reached = 0
    for endpoint in endpoints:
        parsed = _host_port(endpoint)
        if parsed is None:
            found.append(warn("router", f"{endpoint}: not checked (only tcp/tls are dialled)"))
            continue
        proto, host, port = parsed
        try:
            with socket.create_connection((host, port), timeout=timeout_s):
                pass
        except OSError as exc:
            text = f"{endpoint} unreachable ({exc.strerror or exc})"
            if not settings.zenoh_connect and not settings.zenoh_config:
                found.append(
                    warn(
                        "router",
                        f"{text}: no router running at the default endpoint "
                        "(`hyperpalm demo` and `hyperpalm up` start one)",
                    )
                )
            else:
                found.append(
                    fail(
                        "router",
                        f"{text}: start its router (`hyperpalm router`, or the "
                        "compose router) or fix HYPERPALM_ZENOH_CONNECT",
                    )
                )
            continue
        reached += 1
        if proto == "tcp" and not _loopback(host):
            found.append(
                warn(
                    "router",
                    f"{endpoint} reachable, but plain TCP off this machine: use the mutual-TLS "
                    "link from `hyperpalm certs`",
                )
            )
        else:
            found.append(ok("router", f"{endpoint} reachable"))
    return found, reached


def max_clock_offset_ms() -> float:
    """The modes service's limit, read through its manifest (tools import no service)."""
    from hyperpalm_runtime import manifest

    modes = manifest.by_name().get("modes")
    if modes is None:
        return DEFAULT_MAX_OFFSET_MS
    try:
        return float(modes.settings_class()().model_dump()["max_clock_offset_ms"])
    except ValueError:
        return DEFAULT_MAX_OFFSET_MS


def judge_clock(sample: ClockSample | None, limit_ms: float, robot: str) -> Finding:
    """The offset against the modes interlock's limit: beyond it, modes refuses to drive."""
    if sample is None:
        return warn(
            "clock",
            f"no robot {robot!r} answered the clock query (its servo bridge is not running or "
            "not reachable); not measured",
        )
    text = f"offset {sample.offset_ms:+.1f} ms to robot {robot!r} (rtt {sample.rtt_ms:.1f} ms)"
    fix = "run NTP (chrony) on both machines, the robot syncing to the PC"
    if abs(sample.offset_ms) > limit_ms:
        return fail("clock", f"{text}: beyond {limit_ms:.0f} ms, modes will not drive; {fix}")
    if abs(sample.offset_ms) > limit_ms / 2:
        return warn("clock", f"{text}: over half the {limit_ms:.0f} ms limit; {fix}")
    return ok("clock", f"{text}, limit {limit_ms:.0f} ms")


def check_clock(
    open_bus: Callable[[], Bus], limit_ms: float, samples_wanted: int = 3, within_s: float = 3.0
) -> Finding:
    """The best (lowest round trip) of a few queries, as the modes interlock measures them;
    queries are repeated for a while, since routes to the queryable form after the open."""
    bus = open_bus()
    samples: list[ClockSample] = []
    deadline = time.monotonic() + within_s
    try:
        while len(samples) < samples_wanted and time.monotonic() < deadline:
            sample = probe_clock(bus, timeout_s=0.5)
            if sample is not None:
                samples.append(sample)
            else:
                time.sleep(0.1)
    finally:
        bus.close()
    best = min(samples, key=lambda s: s.rtt_ms) if samples else None
    return judge_clock(best, limit_ms, bus.robot)
