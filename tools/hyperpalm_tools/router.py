"""A Zenoh router in a Python session, for a machine where no zenohd is installed."""

from __future__ import annotations

import logging
import signal
import threading

import zenoh

from hyperpalm_runtime.zenoh_bus import router_config

log = logging.getLogger("hyperpalm.router")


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
