"""The README's key table, rendered from the key table in schemas and the service manifests."""

from __future__ import annotations

from collections.abc import Iterable

from hyperpalm_runtime.manifest import ServiceManifest
from hyperpalm_schemas import keys

BEGIN = "<!-- key table: `hyperpalm keys --markdown` writes it from the service manifests -->"
END = "<!-- end of key table -->"


def _names(services: Iterable[ServiceManifest]) -> str:
    return ", ".join(s.name for s in services) or "–"


def _template(name: str) -> str:
    return name.replace("{", "<").replace("}", ">")


def render(services: tuple[ServiceManifest, ...]) -> str:
    """A markdown table: every topic and queryable, who publishes (serves) it and who reads it."""
    rows = [
        "| key (under `hyperpalm/<robot>/`) | message | kind | from → to |",
        "|---|---|---|---|",
    ]
    for t in keys.TOPICS:
        if t in (keys.HEALTH, keys.PARAMS_CHANGED):
            continue
        pubs = [s for s in services if t in s.publishes]
        subs = [s for s in services if t in s.subscribes]
        rows.append(
            f"| `{t.name}` | {t.message.__name__} | {t.kind} | {_names(pubs)} → {_names(subs)} |"
        )
    for query, message in keys.QUERIES.items():
        serves = [s for s in services if query in s.serves]
        asks = [s for s in services if query in s.asks]
        rows.append(
            f"| `{query}` (queryable) | {message.__name__} | query | "
            f"{_names(serves)} → {_names(asks)} |"
        )
    request, reply = keys.PARAM_MESSAGES[keys.PARAMS_SET]
    rows.append(
        f"| `{_template(keys.PARAMS)}`, `{_template(keys.PARAMS_SET)}` (queryables) | "
        f"{request.__name__} → {reply.__name__} | query | every service → console, "
        "`hyperpalm param`, modes (the gait's) |"
    )
    changed = keys.PARAMS_CHANGED
    readers = [s for s in services if changed in s.subscribes]
    rows.append(
        f"| `{_template(changed.name)}` | {changed.message.__name__} | {changed.kind} | "
        f"every service, after a live set → {_names(readers)} |"
    )
    readers = [s for s in services if keys.HEALTH in s.subscribes]
    rows.append(
        f"| `{_template(keys.HEALTH.name)}`, liveliness `{_template(keys.ALIVE)}` | "
        f"{keys.HEALTH.message.__name__} | {keys.HEALTH.kind} | every service → {_names(readers)} |"
    )
    return "\n".join(rows)


def block(services: tuple[ServiceManifest, ...]) -> str:
    """The table between the markers the README holds it in."""
    return f"{BEGIN}\n{render(services)}\n{END}"


def in_text(text: str) -> str:
    """The marked block found in ``text`` (markers included)."""
    start = text.index(BEGIN)
    end = text.index(END, start) + len(END)
    return text[start:end]
