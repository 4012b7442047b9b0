"""Each service's manifest: what it is, where it runs, and the keys it reads and writes.

A service package declares one ``ServiceManifest`` in ``hyperpalm_<service>/manifest.py`` and
names it under the ``hyperpalm.services`` entry-point group of its pyproject, so whatever is
installed here can be listed without importing the services themselves (a manifest imports
only the schemas). The launcher, the link's access control, the compose and Dockerfile checks,
the slim-install test and the README's key table all read these; nothing else says which
service runs where.

``python -m hyperpalm_runtime.manifest`` prints the services installed here.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import importlib.util
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

from hyperpalm_schemas import keys
from hyperpalm_schemas.base import Message
from hyperpalm_schemas.keys import Topic

if TYPE_CHECKING:
    from hyperpalm_runtime.bus import Bus
    from hyperpalm_runtime.service import Service
    from hyperpalm_runtime.settings import HyperpalmSettings

GROUP = "hyperpalm.services"
Side = Literal["operator", "robot"]


@dataclass(frozen=True)
class ServiceManifest:
    """One service, as the rest of the house sees it.

    Every service also publishes ``keys.HEALTH`` (and, after a live set, ``keys.PARAMS_CHANGED``)
    for its own name and holds the liveliness token ``keys.ALIVE``; those are implied and not
    listed.
    """

    name: str
    """The service's name: its ``Service.name``, health key and liveliness token."""
    side: Side
    """Which machine runs it: the operator PC or the robot."""
    module: str
    """Run with ``python -m <module>``."""
    service: str
    """The Service class, ``module:attr``; built as ``Service(bus, Settings())``."""
    settings: str
    """Its settings class, ``module:attr``."""
    subscribes: tuple[Topic[Message], ...] = ()
    publishes: tuple[Topic[Message], ...] = ()
    serves: tuple[str, ...] = ()
    """Queryables it answers (``keys.QUERIES`` names)."""
    asks: tuple[str, ...] = ()
    """Queryables it queries."""
    extras: tuple[str, ...] = ()
    """Optional dependencies its deployed image installs (hardware SDKs)."""
    in_demo: bool = True
    """Whether ``hyperpalm demo`` starts it (the simulated robot stands in for hardware)."""
    fake: Mapping[str, Any] = field(default_factory=dict)
    """Settings that run it with no hardware and no network (the conformance test's)."""

    def __post_init__(self) -> None:
        keys.check_chunk(self.name)
        for topic in (*self.subscribes, *self.publishes):
            if topic not in keys.TOPICS:
                raise ValueError(f"{self.name}: {topic.name!r} is not a topic of keys.TOPICS")
        for implied in (keys.HEALTH, keys.PARAMS_CHANGED):
            if implied in self.publishes:
                raise ValueError(f"{self.name}: its own {implied.name} is implied; do not list it")
        for query in (*self.serves, *self.asks):
            if query not in keys.QUERIES:
                raise ValueError(f"{self.name}: {query!r} is not a queryable of keys.QUERIES")

    def service_class(self) -> Callable[[Bus, Any], Service]:
        """The Service subclass (its constructor takes the bus and its settings)."""
        return _resolve(self.service)

    def settings_class(self) -> type[HyperpalmSettings]:
        return _resolve(self.settings)

    def build(self, bus: Bus, **settings: Any) -> Service:
        """The service on ``bus``, with its settings from the environment and ``settings``."""
        return self.service_class()(bus, self.settings_class()(**settings))

    def runnable(self) -> bool:
        """Whether ``python -m <module>`` would find the module here."""
        try:
            top = importlib.util.find_spec(self.module.split(".")[0])
            return (
                top is not None and importlib.util.find_spec(self.module + ".__main__") is not None
            )
        except (ImportError, ValueError):
            return False


def _resolve(ref: str) -> Any:
    module, _, attr = ref.partition(":")
    return getattr(importlib.import_module(module), attr)


SIDE_ORDER: dict[str, int] = {"operator": 0, "robot": 1}


def installed() -> tuple[ServiceManifest, ...]:
    """Every service installed here, operator side first, then by name."""
    found: dict[str, ServiceManifest] = {}
    for ep in importlib.metadata.entry_points(group=GROUP):
        manifest = ep.load()
        if not isinstance(manifest, ServiceManifest) or manifest.name != ep.name:
            raise TypeError(f"entry point {ep.name} = {ep.value} is not its ServiceManifest")
        found[manifest.name] = manifest
    return tuple(sorted(found.values(), key=lambda m: (SIDE_ORDER[m.side], m.name)))


def by_name() -> dict[str, ServiceManifest]:
    return {m.name: m for m in installed()}


def main() -> int:
    for m in installed():
        pubs = ", ".join(t.name for t in m.publishes) or "-"
        print(f"{m.name:<14} {m.side:<9} python -m {m.module:<24} publishes {pubs}")
    return 0


if __name__ == "__main__":  # the manifests hold the imported module's class, not __main__'s
    from hyperpalm_runtime.manifest import main as listing

    raise SystemExit(listing())
