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

import zenoh

from hyperpalm_runtime.zenoh_bus import router_config

log = logging.getLogger("hyperpalm.router")
DEFAULT_LISTEN = ["tcp/127.0.0.1:7447"]


def run_router(listen: list[str], config_file: str | None = None) -> None:
    """Route until SIGINT/SIGTERM; a config file (e.g. a secure-link one) replaces ``listen``."""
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
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(message)s")
    run_router(args.listen, args.config)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
