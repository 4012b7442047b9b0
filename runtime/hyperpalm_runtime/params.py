"""Live parameters: a service's settings served on the bus, and set while it runs.

``keys.PARAMS`` answers a get at once from the settings in force. ``keys.PARAMS_SET`` checks a
set against the service's own settings model (every field and model validator) and the
service's own rule (``Service.refuse_settings``, e.g. safety limits that may only tighten);
a valid set waits for the next tick boundary, where ``apply_pending`` swaps the whole settings
object in one assignment and the reply goes out with the value now in force; then every setting
goes out on ``keys.PARAMS_CHANGED``, for whatever follows this service's settings. Only the names in
``Service.live_settings`` can change; the rest need a restart with a new config. Every set is
logged, accepted or not.
"""

from __future__ import annotations

import json
import logging
import threading
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from pydantic import ValidationError

from hyperpalm_schemas import Header, ParamReply, ParamRequest, decode, keys
from hyperpalm_schemas.codec import DecodeError

if TYPE_CHECKING:
    from hyperpalm_runtime.bus import Bus
    from hyperpalm_runtime.service import Service
    from hyperpalm_runtime.settings import HyperpalmSettings

log = logging.getLogger("hyperpalm.params")
Reply = Callable[[ParamReply], None]
MAX_PENDING = 16


def values_json(settings: HyperpalmSettings, name: str = "") -> dict[str, str]:
    """Each setting (or the one named) as JSON text."""
    data = settings.model_dump(mode="json")
    if name:
        return {name: json.dumps(data[name])}
    return {k: json.dumps(v) for k, v in data.items()}


def with_value(settings: HyperpalmSettings, name: str, value_json: str) -> HyperpalmSettings:
    """A new settings object with one value changed, validated by the model; ValueError with
    one line saying why if it is not valid."""
    try:
        value = json.loads(value_json)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{name}: {value_json!r} is not JSON ({exc.msg})") from exc
    data = settings.model_dump()
    data[name] = value
    try:
        # model_validate runs the field and model validators but no settings sources: the
        # environment and the config file were read once, at start.
        return type(settings).model_validate(data)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"]) or name
        raise ValueError(f"{where}: {first['msg']}") from exc


class ParamServer:
    """The two queryables of one service, and its pending sets (answered at a tick boundary)."""

    def __init__(self, service: Service) -> None:
        self.service = service
        self._lock = threading.Lock()
        self._pending: list[tuple[ParamRequest, Reply]] = []

    @property
    def settings(self) -> HyperpalmSettings | None:
        return self.service.current_settings()

    def declare(self) -> None:
        """Serve both keys on the service's bus (a no-op for a service without settings)."""
        svc, bus = self.service, self.service.bus
        if self.settings is None:
            return
        bus.serve(keys.params_key(bus.robot, svc.name), self.on_get)
        bus.serve(keys.params_set_key(bus.robot, svc.name), self.on_set)

    def _reply(self, ok: bool, error: str = "", name: str = "") -> ParamReply:
        svc, s = self.service, self.settings
        values = values_json(s, name) if s is not None and (ok or name) else {}
        return ParamReply(
            header=svc.header(),
            service=svc.name,
            ok=ok,
            error=error[:300],
            values_json=values,
            live=tuple(svc.live_settings),
        )

    def _request(self, payload: bytes | None) -> ParamRequest | str:
        if not payload:
            return ParamRequest(header=self.service.header())
        try:
            return decode(payload, ParamRequest)
        except DecodeError as exc:
            return f"malformed request: {exc}".splitlines()[0]

    def _unknown(self, name: str) -> str:
        s = self.settings
        if s is not None and name and name not in type(s).model_fields:
            return f"{self.service.name} has no setting {name!r}"
        return ""

    # --- Zenoh threads: never block ---------------------------------------------------
    def on_get(self, payload: bytes | None, reply: Reply) -> None:
        req = self._request(payload)
        if isinstance(req, str):
            reply(self._reply(False, req))
            return
        error = self._unknown(req.name)
        reply(self._reply(not error, error, "" if error else req.name))

    def on_set(self, payload: bytes | None, reply: Reply) -> None:
        req = self._request(payload)
        if isinstance(req, str):
            reply(self._reply(False, req))
            return
        with self._lock:
            if len(self._pending) >= MAX_PENDING:
                reply(self._reply(False, "too many sets waiting for the loop"))
                return
            self._pending.append((req, reply))
        self.service.bus.wake.set()

    # --- the loop thread, between ticks -----------------------------------------------
    def apply_pending(self) -> None:
        """Validate and apply each waiting set in order; answer each."""
        with self._lock:
            pending, self._pending = self._pending, []
        for req, reply in pending:
            ok, error = self._apply(req)
            try:
                reply(self._reply(ok, error, req.name if req.name in self._fields() else ""))
            except Exception as exc:  # the asker gone, or the bus closing
                log.debug("param reply failed: %s", exc)
            if ok:  # whatever depends on these settings follows without asking again
                svc = self.service
                svc.bus.publish(keys.PARAMS_CHANGED, self._reply(True), service=svc.name)

    def _fields(self) -> dict[str, Any]:
        s = self.settings
        return dict(type(s).model_fields) if s is not None else {}

    def _apply(self, req: ParamRequest) -> tuple[bool, str]:
        svc, old = self.service, self.settings
        name = req.name
        error = self._unknown(name) or ("" if name else "a set names one setting")
        if not error and name not in svc.live_settings:
            error = f"{name} is read at start only: change the config and restart {svc.name}"
        new = None
        if not error and old is not None:
            try:
                new = with_value(old, name, req.value_json)
            except ValueError as exc:
                error = str(exc)
        if new is not None and old is not None and not error:
            error = svc.refuse_settings(old, new)
        source = req.header.source
        if error or new is None or old is None:
            log.warning(
                "%s: set %s = %s from %s refused: %s", svc.name, name, req.value_json, source, error
            )
            return False, error
        try:
            svc.apply_settings(new)
        except Exception as exc:  # what the service derives from them failed: keep the old
            log.exception("%s: applying %s = %s failed", svc.name, name, req.value_json)
            svc.apply_settings(old)
            return False, f"{name}: could not apply: {exc}".splitlines()[0]
        log.info(
            "%s: %s = %s (was %s), set by %s",
            svc.name,
            name,
            values_json(new, name)[name],
            values_json(old, name)[name],
            source,
        )
        return True, ""


class ParamClient:
    """Asks services on the bus for their settings, and sets them (the CLI's and console's)."""

    def __init__(self, bus: Bus, source: str = "params-client") -> None:
        self.bus = bus
        self.source = source
        self._seq = 0

    def _request(self, name: str = "", value_json: str = "") -> ParamRequest:
        self._seq += 1
        return ParamRequest(
            header=Header.make(self.source, self._seq), name=name, value_json=value_json
        )

    def get(self, service: str, name: str = "", timeout_s: float = 2.0) -> ParamReply | None:
        """Every setting of ``service`` (or the one named); None if no such service answers."""
        key = keys.params_key(self.bus.robot, service)
        return self.bus.ask(key, self._request(name), ParamReply, timeout_s)

    def set(self, service: str, name: str, value: Any, timeout_s: float = 2.0) -> ParamReply | None:
        """Set one setting to ``value`` (a Python value, sent as JSON)."""
        key = keys.params_set_key(self.bus.robot, service)
        return self.bus.ask(key, self._request(name, json.dumps(value)), ParamReply, timeout_s)
