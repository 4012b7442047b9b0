"""Checks that services contribute through the ``hyperpalm.doctor`` entry points: the tools
never import a service, and a check whose service is not installed here is not needed here."""

from __future__ import annotations

from importlib.metadata import entry_points
from pathlib import Path

from hyperpalm_tools.doctor import Finding, fail, ok

GROUP = "hyperpalm.doctor"
EXPECTED = {"hand-model": "gesture service", "calibration": "servo bridge"}
"""The plug-ins the workspace has, by entry-point name, with whose they are."""


def run_plugins(robot: str, calibration: Path | None) -> list[Finding]:
    found: list[Finding] = []
    names = set()
    for ep in sorted(entry_points(group=GROUP), key=lambda e: e.name):
        names.add(ep.name)
        try:
            rows = ep.load()(robot=robot, calibration=calibration)
        except Exception as exc:  # a crashing check is its own FAIL; the others still run
            found.append(fail(ep.name, f"the check itself failed: {type(exc).__name__}: {exc}"))
            continue
        found += [Finding(status, check, detail) for status, check, detail in rows]
    for name, owner in EXPECTED.items():
        if name not in names:
            found.append(ok(name.replace("-", " "), f"not needed here (no {owner})"))
    return found
