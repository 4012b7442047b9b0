"""Who may reach the page and use its controls: the Host allow-list and per-page tokens.

A browser sends the Host it was pointed at, so a page of another site whose name was
re-pointed at this machine (DNS rebinding) arrives with that site's name as Host, and its
Origin equal to it. Only names on the allow-list reach any file or the WebSocket: loopback
ones always, any other name or address only when the settings list it (a shared console).
"""

from __future__ import annotations

import hmac
import ipaddress
import re
import secrets
from collections import deque
from collections.abc import Iterable

LOOPBACK_HOSTS: tuple[str, ...] = ("127.0.0.1", "localhost", "::1")
"""Host names the page is always served to (with or without the served port)."""

_NAME = re.compile(r"[a-z0-9]([a-z0-9.-]*[a-z0-9])?")
_HOST_HEADER = re.compile(
    r"(?:\[(?P<v6>[0-9a-f:.]+)\]|(?P<name>[a-z0-9.-]+))(?::(?P<port>[0-9]{1,5}))?"
)


def canonical_host(host: str) -> str:
    """One spelling per host: IP literals in their standard form, names in lower case.

    Raises ValueError for anything that is not a bare name or address (a port, a path,
    user info), so an allow-list entry can never match more than it says.
    """
    h = host.strip().lower()
    if h.startswith("[") and h.endswith("]"):
        h = h[1:-1]
    try:
        return str(ipaddress.ip_address(h))
    except ValueError:
        pass
    if not _NAME.fullmatch(h):
        raise ValueError(f"{host!r} is not a host name or address (no port, no scheme)")
    return h


def is_loopback(host: str) -> bool:
    """True for ``localhost`` and loopback addresses; False for names, 0.0.0.0, :: and LANs."""
    if host.strip().lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip().strip("[]")).is_loopback
    except ValueError:
        return False


def host_allowed(values: list[str], allowed: frozenset[str], port: int) -> bool:
    """Whether a request's Host header values name this server.

    Exactly one Host header, naming an allowed host, with no port or the served one.
    """
    if len(values) != 1:
        return False
    m = _HOST_HEADER.fullmatch(values[0].strip().lower())
    if m is None or (m["port"] is not None and int(m["port"]) != port):
        return False
    try:
        name = canonical_host(m["v6"] or m["name"])
    except ValueError:
        return False
    return name in allowed


class PageTokens:
    """The tokens of the last ``keep`` pages served: a WebSocket showing one came from a page
    this console served, not from a script that only reached the port."""

    def __init__(self, keep: int = 32) -> None:
        self._tokens: deque[str] = deque(maxlen=keep)

    def issue(self) -> str:
        token = secrets.token_urlsafe(24)
        self._tokens.append(token)
        return token

    def valid(self, token: object) -> bool:
        if not isinstance(token, str) or not token:
            return False
        # Compare with every kept token in constant time: no early exit hints at a prefix.
        return any([hmac.compare_digest(token, t) for t in self._tokens])


def allow_list(extra: Iterable[str], bind_host: str) -> frozenset[str]:
    """Loopback names, the configured ones, and the bind address when it is loopback (so the
    URL the console prints, e.g. http://127.0.0.2:8080/, opens)."""
    names = {canonical_host(h) for h in (*LOOPBACK_HOSTS, *extra)}
    if is_loopback(bind_host):
        names.add(canonical_host(bind_host))
    return frozenset(names)
