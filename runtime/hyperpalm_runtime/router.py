"""A Zenoh router in a Python session, for a machine where no zenohd is installed.

``python -m hyperpalm_runtime.router --config robot.json5`` is each machine's router in the
compose files (both images carry the runtime; the robot image has no ``hyperpalm`` command),
and ``hyperpalm router`` is the same function. The library's zenoh is the router's zenoh, so the
two sides never disagree on a version, and the configs `hyperpalm certs` writes are the ones the
security tests run.
"""

from __future__ import annotations

import argparse
import logging
import signal
import threading

from hyperpalm_runtime.priority import set_realtime

log = logging.getLogger("hyperpalm.router")
DEFAULT_LISTEN = ["tcp/127.0.0.1:7447"]
PRIORITY = 15
"""Every router's SCHED_FIFO priority (``--realtime`` in the compose files, the demo's and the
bench's): above the loops whose messages it carries (servo bridge 12 on the robot; camera 8,
pose 9, modes 10 on the PC), below the gait's trot loop (20), which must never wait."""


def run_router(listen: list[str], config_file: str | None = None, realtime: int = 0) -> None:
    """Route until SIGINT/SIGTERM; a config file (e.g. a secure-link one) replaces ``listen``.

    ``realtime`` > 0 asks for SCHED_FIFO at that priority (where permitted) before Zenoh starts
    its threads, which inherit it: every message between two services of a machine passes
    through its router, the gait's joint targets to the servo bridge included, so an ordinary
    router starved by other work starves the loops behind it (gaps of 0.1-1 s under three busy
    processes, in the fault rig)."""
    import zenoh  # here, so that the CLI reads PRIORITY without loading Zenoh

    from hyperpalm_runtime.zenoh_bus import router_config

    if realtime > 0 and set_realtime(realtime):
        log.info("router at SCHED_FIFO %d", realtime)
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    conf = zenoh.Config.from_file(config_file) if config_file else router_config(listen)
    session = zenoh.open(conf)
    where = config_file or ", ".join(listen)
    log.info("zenoh router %s listening on %s", session.zid(), where)
    try:
        stop.wait()
    finally:
        session.close()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m hyperpalm_runtime.router", description=__doc__)
    p.add_argument("--listen", nargs="+", default=DEFAULT_LISTEN, help="endpoints to listen on")
    p.add_argument("--config", default=None, help="a zenoh JSON5 file; replaces --listen")
    p.add_argument(
        "--realtime",
        type=int,
        default=PRIORITY,
        metavar="PRIORITY",
        help=f"SCHED_FIFO priority where permitted (default {PRIORITY}; 0: ordinary)",
    )
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(message)s")
    run_router(args.listen, args.config, args.realtime)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
