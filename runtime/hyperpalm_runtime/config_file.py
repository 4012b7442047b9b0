"""Writing settings back to the TOML config file that ``HYPERPALM_CONFIG`` names."""

from __future__ import annotations

import json
import os
import tomllib
from pathlib import Path
from typing import Any

DEFAULT_FILE = "hyperpalm.toml"


def config_path(explicit: str | Path | None = None) -> Path:
    """``explicit``, else ``$HYPERPALM_CONFIG``, else ``hyperpalm.toml`` here."""
    return Path(explicit or os.environ.get("HYPERPALM_CONFIG") or DEFAULT_FILE)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string takes the same escapes
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise ValueError(f"cannot write {value!r} to TOML")


def render_toml(tables: dict[str, dict[str, Any]]) -> str:
    """Top-level tables of scalars and lists (what settings sections hold); None is left out."""
    out: list[str] = []
    for section, values in tables.items():
        out.append(f"[{section}]")
        out += [f"{k} = {_toml_value(v)}" for k, v in values.items() if v is not None]
        out.append("")
    return "\n".join(out)


def save_section(path: Path, section: str, values: dict[str, Any]) -> None:
    """Merge ``values`` into ``[section]`` of the TOML file (created if missing). The other
    sections and keys are kept; comments are not."""
    data: dict[str, Any] = tomllib.loads(path.read_text()) if path.is_file() else {}
    data[section] = {**data.get(section, {}), **values}
    tables = {k: v for k, v in data.items() if isinstance(v, dict)}
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(render_toml(tables))
    tmp.replace(path)  # whole or not at all: a service starting meanwhile reads one or the other
