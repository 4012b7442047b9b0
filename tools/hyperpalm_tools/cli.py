"""The ``hyperpalm`` command: run, inspect, record and replay the system."""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hyperpalm_runtime.config_errors import EXIT_CODE, as_config_error
from hyperpalm_runtime.router import PRIORITY as ROUTER_PRIORITY
from hyperpalm_runtime.settings import RuntimeSettings
from hyperpalm_schemas import DecodeError, keys
from hyperpalm_tools.launcher import (
    PROFILE_NAMES,
    Launcher,
    by_name,
    check_settings,
    installed,
    port_open,
    profile,
)

DEFAULT_ROUTER = ("127.0.0.1", 7447)
CHECK_TIMEOUT_S = 300.0
"""``demo --check`` with no ``--duration`` gives up after this long."""


def _bus(settings: RuntimeSettings | None = None):  # type: ignore[no-untyped-def]
    from hyperpalm_runtime.zenoh_bus import ZenohBus

    return ZenohBus(settings or RuntimeSettings())


def _wait_for_signal(duration: float | None) -> None:
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    stop.wait(duration)


def _wait_until(done: Callable[[], bool], timeout_s: float) -> None:
    """Until ``done()``, a signal, or ``timeout_s``."""
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    deadline = time.monotonic() + timeout_s
    while not stop.wait(0.5) and time.monotonic() < deadline and not done():
        pass


def cmd_keys(args: argparse.Namespace) -> int:
    if args.markdown:
        from hyperpalm_tools.key_table import block

        print(block(tuple(by_name().values())))
        return 0
    robot = RuntimeSettings().robot
    width = max(len(t.pattern(robot)) for t in keys.TOPICS)
    for t in keys.TOPICS:
        name = t.message.__name__
        print(f"{t.pattern(robot):<{width}}  {name:<14} {t.kind:<6} {t.side:<8} {t.description}")
    query = keys.modes_query_key(robot)
    print(f"{query:<{width}}  {'ModeState':<14} query  operator current mode state")
    return 0


def cmd_services(args: argparse.Namespace) -> int:
    from hyperpalm_runtime import manifest

    return manifest.main()


def cmd_echo(args: argparse.Namespace) -> int:
    from hyperpalm_tools.mcap_io import summarise

    bus = _bus()
    last: dict[str, float] = {}

    def show(key: str, payload: bytes) -> None:
        now = time.monotonic()
        if args.rate and now - last.get(key, 0.0) < 1.0 / args.rate:
            return
        last[key] = now
        try:
            body = summarise(payload)
        except DecodeError as exc:
            body = {"malformed": str(exc)[:200]}
        print(key, json.dumps(body, default=str), flush=True)

    bus.subscribe_raw(args.key_expr, show)
    _wait_for_signal(args.duration)
    bus.close()
    return 0


def cmd_record(args: argparse.Namespace) -> int:
    from hyperpalm_tools.mcap_io import McapRecorder, RecordOptions

    bus = _bus()
    options = RecordOptions(
        raw=args.raw,
        jpeg_quality=args.jpeg_quality,
        depth_hz=args.depth_hz,
        json_channels=not args.no_json,
        foxglove=not args.no_foxglove,
        preview_hz=args.preview_hz,
        preview_width=args.preview_width,
        plot_hz=args.plot_hz,
        robot=bus.robot,
    )
    with open(args.file, "wb") as f:
        rec = McapRecorder(f, options)
        for expr in args.keys or [f"{keys.ROOT}/{bus.robot}/**"]:
            bus.subscribe_raw(expr, rec.write)
        print(f"recording to {args.file}; Ctrl-C to stop", file=sys.stderr)
        started = time.monotonic()
        _wait_for_signal(args.duration)
        rec.finish()  # first: callbacks still running after this are dropped
        bus.close()
    elapsed = time.monotonic() - started
    size_mb = Path(args.file).stat().st_size / 1e6
    rate = size_mb / elapsed * 60 if elapsed > 0 else 0.0
    print(
        f"recorded {rec.count} messages in {elapsed:.1f} s: {size_mb:.1f} MB, "
        f"{rate:.1f} MB per minute",
        file=sys.stderr,
    )
    return 0


def _selection(args: argparse.Namespace):  # type: ignore[no-untyped-def]
    from hyperpalm_tools.mcap_io import Selection

    return Selection(
        keys=args.keys or (), exclude=args.exclude or (), start_s=args.start, end_s=args.end
    )


def cmd_replay(args: argparse.Namespace) -> int:
    from hyperpalm_tools.mcap_io import keys_in, read_recording, replay

    path = Path(args.file)
    selection = _selection(args)
    bus = _bus()
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    # Puts right after open() can be lost while routes form: wait (bounded) for subscribers.
    wanted = keys_in(path, selection)
    deadline = time.monotonic() + args.warmup
    while time.monotonic() < deadline and not all(bus.has_subscribers(k) for k in wanted):
        time.sleep(0.05)
    total = 0
    while not stop.is_set():
        messages = read_recording(path, selection=selection)
        total += replay(messages, bus.put_raw, args.speed, stop, not args.keep_stamps).sent
        if not args.loop:
            break
    bus.close()
    print(f"replayed {total} messages", file=sys.stderr)
    return 0


def _census(args: argparse.Namespace, pattern: str):  # type: ignore[no-untyped-def]
    from hyperpalm_tools.introspect import Census

    bus = _bus()
    census = Census(time.monotonic_ns, window=args.window)
    bus.subscribe_raw(pattern, census.on_message)
    return bus, census


def cmd_list(args: argparse.Namespace) -> int:
    robot = RuntimeSettings().robot
    bus, census = _census(args, f"{keys.ROOT}/{robot}/**" if not args.all else f"{keys.ROOT}/**")
    _wait_for_signal(args.duration)
    bus.close()
    print("\n".join(census.table()))
    return 0


def _watch(args: argparse.Namespace, line: str) -> int:
    bus, census = _census(args, args.key)
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    end = time.monotonic() + args.duration if args.duration else None
    while not stop.wait(1.0):
        for key, stats in sorted(census.keys.items()):
            prefix = f"{key}: " if len(census.keys) > 1 else ""
            print(prefix + getattr(stats, line)(), flush=True)
        if not census.keys:
            print("no messages yet", flush=True)
        if end is not None and time.monotonic() >= end:
            break
    bus.close()
    return 0


def cmd_urdf(args: argparse.Namespace) -> int:
    from hyperpalm_robot.urdf import build_urdf

    text = build_urdf()
    if args.output:
        Path(args.output).write_text(text)
    else:
        sys.stdout.write(text)
    return 0


def cmd_foxglove(args: argparse.Namespace) -> int:
    from hyperpalm_tools.foxglove_live import LiveView

    bus = _bus()
    view = LiveView(bus, args.host, args.port, args.preview_hz)
    print(f"Foxglove WebSocket on ws://{args.host}:{view.port}; Ctrl-C to stop", file=sys.stderr)
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    end = time.monotonic() + args.duration if args.duration else None
    while True:
        view.publish_description()
        if stop.wait(5.0) or (end is not None and time.monotonic() >= end):
            break
    view.close()
    bus.close()
    print(f"sent {view.sent} Foxglove messages", file=sys.stderr)
    return 0


def cmd_router(args: argparse.Namespace) -> int:
    from hyperpalm_tools.router import run_router

    run_router(args.listen, args.config, args.realtime)
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    spec = by_name().get(args.service)
    if spec is None:
        known = ", ".join(by_name()) or "none"
        print(f"{args.service}: not installed here (installed: {known})", file=sys.stderr)
        return 2
    os.execv(sys.executable, [sys.executable, "-m", spec.module])
    return 0


def _launch(names: list[str], env: dict[str, str], router: bool) -> Launcher:
    os.environ.update(env)  # what the children get, so the check reads what they will
    check_settings(names)
    launcher = Launcher(env)
    if router and not port_open(*DEFAULT_ROUTER):
        launcher.start("router", [sys.executable, "-m", "hyperpalm_tools", "router"])
        for _ in range(50):
            if port_open(*DEFAULT_ROUTER):
                break
            time.sleep(0.1)
    for name in names:
        spec = by_name().get(name)
        if spec is not None and installed(spec):
            launcher.start_service(spec)
        else:
            print(f"{name}: not installed here, skipped", file=sys.stderr)
    return launcher


def cmd_up(args: argparse.Namespace) -> int:
    names = args.services or list(profile(args.profile))
    unknown = sorted(set(names) - set(by_name()))
    if unknown:
        known = ", ".join(by_name()) or "none"
        print(f"not installed here: {', '.join(unknown)} (installed: {known})", file=sys.stderr)
        return 2
    launcher = _launch(names, {}, not args.no_router)
    try:
        _wait_for_signal(args.duration)
    finally:
        launcher.stop()
    return 0


DEMO_YAW_MAX_RAD = 0.15
"""Modes' body-yaw limit in ``hyperpalm demo`` (0.3 by default): past it the body turns on the
spot. The demo's photo hand yaws at most 25° while its pose stays trusted, which takes the body
to 0.21 rad, so with the default limit the demo would never show Two's turn."""


def cmd_demo(args: argparse.Namespace) -> int:
    from hyperpalm_tools.demo_monitor import DemoMonitor

    env = {
        "HYPERPALM_MODES_YAW_MAX": os.environ.get("HYPERPALM_MODES_YAW_MAX", str(DEMO_YAW_MAX_RAD)),
        "HYPERPALM_CAMERA_DRIVER": os.environ.get("HYPERPALM_CAMERA_DRIVER", "demo"),
        "HYPERPALM_SERVO_BRIDGE_DRIVER": os.environ.get("HYPERPALM_SERVO_BRIDGE_DRIVER", "sim"),
        "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
    }
    names = [n for n in profile("demo") if not (args.no_console and n == "console")]
    launcher = _launch(names, env, router=True)
    console = by_name().get("console")
    if "console" in names and console is not None and installed(console):
        port = os.environ.get("HYPERPALM_CONSOLE_PORT", "8080")
        print(f"\n  HyperPalm console: http://127.0.0.1:{port}\n", flush=True)
    monitor = DemoMonitor(_bus())
    try:
        if args.check:
            _wait_until(monitor.passed, args.duration or CHECK_TIMEOUT_S)
        else:
            _wait_for_signal(args.duration)
        dead = launcher.dead()  # before stop(), which ends them all
    finally:
        monitor.close()
        launcher.stop()
    print(monitor.summary())
    if args.check:
        problems = monitor.problems(dead, modes=True)
        for p in problems:
            print(f"demo check failed: {p}", file=sys.stderr)
        return 1 if problems else 0
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="hyperpalm", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser(
        "demo", help="the whole pipeline on the demo source with the simulated robot"
    )
    p.add_argument("--duration", type=float, default=None, help="stop after this many seconds")
    p.add_argument("--no-console", action="store_true")
    p.add_argument(
        "--check",
        action="store_true",
        help="exit 1 unless every stage produced output and each mode (One linear, Two angular, "
        "Three both) engaged, moved the simulated robot its way and stopped on Close; ends as "
        f"soon as all have, or after --duration (default {CHECK_TIMEOUT_S:.0f} s)",
    )
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("up", help="start services as separate processes (and a router)")
    p.add_argument(
        "services",
        nargs="*",
        metavar="SERVICE",
        help="services installed here (hyperpalm services)",
    )
    p.add_argument("--profile", choices=PROFILE_NAMES, default="operator")
    p.add_argument("--no-router", action="store_true", help="do not start a local router")
    p.add_argument("--duration", type=float, default=None)
    p.set_defaults(func=cmd_up)

    p = sub.add_parser("run", help="run one service in the foreground")
    p.add_argument("service", help="a service installed here (hyperpalm services)")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("router", help="a Zenoh router (no zenohd needed)")
    p.add_argument("--listen", nargs="+", default=["tcp/127.0.0.1:7447"])
    p.add_argument("--config", default=None, help="a zenoh JSON5 file (replaces --listen)")
    p.add_argument(
        "--realtime",
        type=int,
        default=ROUTER_PRIORITY,
        metavar="PRIORITY",
        help=f"SCHED_FIFO priority where permitted (default {ROUTER_PRIORITY}; 0: ordinary)",
    )
    p.set_defaults(func=cmd_router)

    p = sub.add_parser("keys", help="list every key with its message type")
    p.add_argument(
        "--markdown",
        action="store_true",
        help="the README's table: each key's publishers and readers, from the service manifests",
    )
    p.set_defaults(func=cmd_keys)

    p = sub.add_parser("services", help="the services installed here, from their manifests")
    p.set_defaults(func=cmd_services)

    p = sub.add_parser("echo", help="print decoded messages on a key expression")
    p.add_argument("key_expr")
    p.add_argument("--rate", type=float, default=0.0, help="at most this many lines/s per key")
    p.add_argument("--duration", type=float, default=None)
    p.set_defaults(func=cmd_echo)

    p = sub.add_parser(
        "record",
        help="record keys into an MCAP file (JPEG colour, lossless depth, Foxglove channels)",
    )
    p.add_argument("file")
    p.add_argument(
        "--keys", nargs="+", default=None, help="key expressions (default: this robot's keys)"
    )
    p.add_argument("--duration", type=float, default=None)
    p.add_argument("--raw", action="store_true", help="keep every payload exactly as sent")
    p.add_argument("--jpeg-quality", type=int, default=50, help="raw colour frames as JPEG")
    p.add_argument(
        "--depth-hz", type=float, default=0.5, help="depth frames kept per second (0: all)"
    )
    p.add_argument("--preview-hz", type=float, default=5.0, help="Foxglove images, depth, skeleton")
    p.add_argument(
        "--preview-width", type=int, default=320, help="Foxglove images' width (0: full size)"
    )
    p.add_argument("--plot-hz", type=float, default=20.0, help="JSON plots and transforms (0: all)")
    p.add_argument("--no-json", action="store_true", help="skip the JSON plot channels")
    p.add_argument("--no-foxglove", action="store_true", help="skip the Foxglove channels")
    p.set_defaults(func=cmd_record)

    p = sub.add_parser(
        "replay", help="replay an MCAP recording onto the bus, re-timed to look live"
    )
    p.add_argument("file")
    p.add_argument("--speed", type=float, default=1.0, help="time factor; 0 = as fast as possible")
    p.add_argument("--keys", nargs="+", default=None, help="only keys matching these expressions")
    p.add_argument("--exclude", nargs="+", default=None, help="not keys matching these")
    p.add_argument("--start", type=float, default=0.0, help="from this many s into the file")
    p.add_argument("--end", type=float, default=None, help="up to this many s into the file")
    p.add_argument("--loop", action="store_true")
    p.add_argument(
        "--keep-stamps",
        action="store_true",
        help="send the recorded header stamps (live services reject them as stale)",
    )
    p.add_argument(
        "--warmup", type=float, default=1.0, help="longest wait for subscribers first (s)"
    )
    p.set_defaults(func=cmd_replay)

    p = sub.add_parser("list", help="live keys with message type, publisher, rate, bandwidth")
    p.add_argument("--duration", type=float, default=2.0, help="listen this long (s)")
    p.add_argument("--all", action="store_true", help="every robot, not just this one")
    p.add_argument("--window", type=int, default=1000)
    p.set_defaults(func=cmd_list)

    for name, line, text in (
        ("hz", "hz_line", "the rate of a key (expression), every second"),
        ("bw", "bw_line", "the bandwidth of a key (expression), every second"),
    ):
        p = sub.add_parser(name, help=text)
        p.add_argument("key")
        p.add_argument("--window", type=int, default=100, help="messages averaged over")
        p.add_argument("--duration", type=float, default=None)
        p.set_defaults(func=lambda a, _line=line: _watch(a, _line))

    p = sub.add_parser("urdf", help="the robot's URDF, from its one description")
    p.add_argument("-o", "--output", default=None, help="write here (default: stdout)")
    p.set_defaults(func=cmd_urdf)

    p = sub.add_parser("foxglove", help="live view for Foxglove (WebSocket protocol)")
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, default=8765, help="0: any free port")
    p.add_argument("--preview-hz", type=float, default=10.0)
    p.add_argument("--duration", type=float, default=None)
    p.set_defaults(func=cmd_foxglove)

    from hyperpalm_tools.security.commands import add_parsers as add_security_parsers

    add_security_parsers(sub)
    from hyperpalm_tools.bench import add_parser as add_bench_parser
    from hyperpalm_tools.param_cli import add_parser as add_param_parser

    add_param_parser(sub)
    from hyperpalm_tools.doctor.command import add_parser as add_doctor_parser

    add_doctor_parser(sub)

    add_bench_parser(sub)
    add_plugin_parsers(sub)
    return parser


def add_plugin_parsers(sub: Any) -> None:
    """Commands that installed packages add through the ``hyperpalm.commands`` entry points
    (``hyperpalm data`` and ``hyperpalm enrol`` come from the gesture package: operator side
    only, so the robot side, which installs no gesture package, has neither command)."""
    from importlib.metadata import entry_points

    for ep in sorted(entry_points(group="hyperpalm.commands"), key=lambda e: e.name):
        ep.load()(sub)


def main(argv: list[str] | None = None) -> int:
    """Run one command; a configuration error is one line on stderr and exit code 2."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except ValueError as exc:
        err = as_config_error(exc)
        if err is None:
            raise
        print(f"hyperpalm {args.command}: {err}", file=sys.stderr)
        return EXIT_CODE


if __name__ == "__main__":
    sys.exit(main())
