"""The console's live-settings panel: the operator services' live settings, read on a thread,
set from the page, and saved to the TOML config.

Queries block (up to a timeout), so they never run in the tick or on the web server's loop:
the page's commands queue work for one worker thread, whose results the next state shows.
"""

from __future__ import annotations

import json
import logging
import queue
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hyperpalm_runtime import Bus
from hyperpalm_runtime.config_file import config_path, save_section
from hyperpalm_runtime.params import ParamClient
from hyperpalm_schemas import ParamReply

log = logging.getLogger("hyperpalm.console.params")
SERVICES = ("modes", "gesture", "pose")
"""Whose live settings the panel shows: the mapping, the classifier, the pose method."""


@dataclass
class Outcome:
    """What the last set or save did, for the page's status line."""

    what: str
    ok: bool
    detail: str

    def as_dict(self) -> dict[str, Any]:
        return {"what": self.what, "ok": self.ok, "detail": self.detail}


class ParamPanel:
    """Keeps the live settings of ``SERVICES`` fresh, and carries out the page's sets."""

    def __init__(
        self, bus: Bus, period_s: float, config: Path | None = None, timeout_s: float = 2.0
    ) -> None:
        self.client = ParamClient(bus, source="console")
        self.period_s = period_s
        self.config = config
        self.timeout_s = timeout_s
        self._lock = threading.Lock()
        self._live: dict[str, dict[str, Any]] = {}
        self._last: Outcome | None = None
        self._work: queue.Queue[tuple[str, str, str, Any]] = queue.Queue(maxsize=32)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="console-params", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()

    # --- what the page sees ------------------------------------------------------------
    def report(self) -> dict[str, Any]:
        with self._lock:
            return {
                "services": {k: dict(v) for k, v in self._live.items()},
                "last": self._last.as_dict() if self._last else None,
                "config": str(config_path(self.config)),
            }

    # --- what the page asks (the server's loop: only queue) ------------------------------
    def submit_set(self, service: Any, name: Any, value: Any) -> dict[str, Any]:
        if service not in SERVICES or not isinstance(name, str) or not name:
            return {"ok": False, "error": f"no live setting {service}.{name} on this panel"}
        return self._queue(("set", service, name, value))

    def submit_save(self) -> dict[str, Any]:
        return self._queue(("save", "", "", None))

    def _queue(self, job: tuple[str, str, str, Any]) -> dict[str, Any]:
        try:
            self._work.put_nowait(job)
        except queue.Full:
            return {"ok": False, "error": "too many settings changes waiting"}
        return {"ok": True, "queued": True}

    # --- the worker thread ---------------------------------------------------------------
    def _run(self) -> None:
        next_refresh = 0.0
        while not self._stop.is_set():
            wait = max(0.0, next_refresh - time.monotonic())
            try:
                job = self._work.get(timeout=wait)
            except queue.Empty:
                job = None
            try:
                if job is None:
                    for service in SERVICES:
                        self._refresh(service)
                    next_refresh = time.monotonic() + self.period_s
                elif job[0] == "set":
                    self._set(job[1], job[2], job[3])
                else:
                    self._save()
            except Exception as exc:  # the bus closing at shutdown, or a transient error
                log.debug("params panel: %s", exc)
                time.sleep(self.period_s)

    def _keep(self, service: str, reply: ParamReply | None) -> None:
        with self._lock:
            if reply is None or not reply.ok:
                self._live.pop(service, None)  # not running (or not answering): not shown
                return
            self._live[service] = {
                n: json.loads(v) for n, v in reply.values_json.items() if n in reply.live
            }

    def _refresh(self, service: str) -> None:
        self._keep(service, self.client.get(service, timeout_s=self.timeout_s))

    def _outcome(self, outcome: Outcome) -> None:
        with self._lock:
            self._last = outcome
        (log.info if outcome.ok else log.warning)("%s: %s", outcome.what, outcome.detail)

    def _set(self, service: str, name: str, value: Any) -> None:
        reply = self.client.set(service, name, value, timeout_s=self.timeout_s)
        what = f"{service}.{name}"
        if reply is None:
            self._outcome(Outcome(what, False, f"{service} did not answer"))
        elif not reply.ok:
            self._outcome(Outcome(what, False, reply.error))
        else:
            self._outcome(Outcome(what, True, f"= {reply.values_json.get(name, '?')}"))
        self._refresh(service)

    def _save(self) -> None:
        path = config_path(self.config)
        with self._lock:
            live = {k: dict(v) for k, v in self._live.items()}
        if not live:
            self._outcome(Outcome("save", False, "no live settings to save"))
            return
        try:
            for service, values in live.items():
                save_section(path, service, values)
        except (OSError, ValueError) as exc:
            self._outcome(Outcome("save", False, f"{path}: {exc}"))
            return
        self._outcome(Outcome("save", True, f"{', '.join(live)} saved to {path}"))
