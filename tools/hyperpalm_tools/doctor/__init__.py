"""``hyperpalm doctor``: check an installation and say what to fix, one line per check.

Each check is a small function returning Findings; a FAIL makes the command exit 1. What is
absent by design on this machine (no camera on a PC running the demo, no servo bridge on the
operator side) is a warn or an ok, never a FAIL.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

Status = Literal["ok", "warn", "FAIL"]


@dataclass(frozen=True)
class Finding:
    """One line of the report: a status, what was checked, and what was found or what to do."""

    status: Status
    check: str
    detail: str

    def line(self) -> str:
        return f"{self.status:<4} {self.check:<14} {self.detail}"


def ok(check: str, detail: str) -> Finding:
    return Finding("ok", check, detail)


def warn(check: str, detail: str) -> Finding:
    return Finding("warn", check, detail)


def fail(check: str, detail: str) -> Finding:
    return Finding("FAIL", check, detail)
