"""Configuration mistakes as one line naming the setting: unknown names, bad values, bad files.

A service's own environment prefix (``HYPERPALM_GESTURE_``) and its TOML table (``[gesture]``)
hold only its settings, so a typo there is an error that names the closest valid key, never a
value silently ignored. Variables whose prefix names no service (``HYPERPALM_DATA``,
``HYPERPALM_HARDWARE``, ...) are not checked against any service.
"""

from __future__ import annotations

import contextlib
import difflib
import os
import sys
import tomllib
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

from pydantic import ValidationError
from pydantic_settings import SettingsError

if TYPE_CHECKING:
    from hyperpalm_runtime.settings import HyperpalmSettings

CONFIG_ENV = "HYPERPALM_CONFIG"
EXIT_CODE = 2
"""What a process exits with on a configuration error (as argparse does on a usage error)."""


SETTINGS_CLASSES: dict[str, type[HyperpalmSettings]] = {}
"""Every settings class by name (a ValidationError's title), filled as each is defined."""


class ConfigError(ValueError):
    """A user's configuration mistake; ``str()`` is one line that names the setting."""


def did_you_mean(name: str, valid: Iterable[str]) -> str:
    """``"; did you mean X?"`` for the closest of ``valid``, or ``""`` if none is close."""
    close = difflib.get_close_matches(name, list(valid), n=1, cutoff=0.6)
    return f"; did you mean {close[0]}?" if close else ""


def env_name(cls: type[HyperpalmSettings], field: str) -> str:
    return (str(cls.model_config.get("env_prefix", "")) + field).upper()


def checked_prefixes(cls: type[HyperpalmSettings]) -> tuple[str, ...]:
    """The environment prefixes whose every variable must be a setting of ``cls``."""
    if cls.owned_env_prefixes is not None:
        return cls.owned_env_prefixes
    prefix = str(cls.model_config.get("env_prefix", "")).upper()
    return () if prefix in ("", "HYPERPALM_") else (prefix,)


def check_environment(cls: type[HyperpalmSettings], environ: Mapping[str, str]) -> None:
    """ConfigError for a variable under one of ``cls``'s prefixes that is not its setting."""
    prefixes = checked_prefixes(cls)
    if not prefixes:
        return
    valid = {env_name(cls, f): f for f in cls.model_fields}
    env_prefix = str(cls.model_config.get("env_prefix", "")).upper()
    for var in sorted(environ):
        upper = var.upper()
        if upper.startswith(prefixes) and upper not in valid:
            # compare the names after the prefix: the shared prefix would make any name close
            close = difflib.get_close_matches(
                upper.removeprefix(env_prefix).lower(), list(valid.values()), n=1, cutoff=0.6
            )
            hint = f"; did you mean {env_name(cls, close[0])}?" if close else ""
            raise ConfigError(f"{var}: no such {cls.toml_section} setting{hint}")


def config_file(environ: Mapping[str, str] = os.environ) -> Path | None:
    """The file ``HYPERPALM_CONFIG`` names (None if unset or empty); ConfigError if missing."""
    value = environ.get(CONFIG_ENV, "")
    if not value:
        return None
    path = Path(value).expanduser()
    if not path.is_file():
        raise ConfigError(f"{CONFIG_ENV}={value}: no such file")
    return path


def read_section(path: Path, cls: type[HyperpalmSettings]) -> dict[str, Any]:
    """``cls``'s table of the TOML file, checked: every key a setting, every top-level entry a
    table. ConfigError on a syntax error or an unknown key."""
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ConfigError(f"{CONFIG_ENV}={path}: not a readable TOML file ({exc})") from None
    loose = [k for k, v in data.items() if not isinstance(v, dict)]
    if loose:
        raise ConfigError(
            f"{path}: {loose[0]!r} is outside any table; settings go in their service's table, "
            f"e.g. [{cls.toml_section}]"
        )
    table = data.get(cls.toml_section, {})
    for key in table:
        if key not in cls.model_fields:
            raise ConfigError(
                f"[{cls.toml_section}] {key} in {path}: no such setting"
                + did_you_mean(key, cls.model_fields)
            )
    return dict(table)


def _source(cls: type[HyperpalmSettings], field: str, environ: Mapping[str, str]) -> str:
    """Where the value of ``field`` came from, as the user wrote it."""
    name = env_name(cls, field)
    for var, value in environ.items():
        if var.upper() == name:
            return f"{var}={value}"
    path = config_file(environ)
    if path is not None and field in read_section(path, cls):
        return f"[{cls.toml_section}] {field} in {path}"
    return f"{cls.toml_section} setting {field}"  # given by the program (e.g. a CLI flag)


def describe(
    cls: type[HyperpalmSettings], exc: ValidationError, environ: Mapping[str, str] = os.environ
) -> str:
    """A ValidationError of ``cls`` as one line: each bad setting, where it came from, why."""
    parts = []
    for err in exc.errors():
        msg = str(err["msg"]).removeprefix("Value error, ").replace("\n", " ")
        loc = err["loc"]
        if loc and isinstance(loc[0], str) and loc[0] in cls.model_fields:
            parts.append(f"{_source(cls, loc[0], environ)}: {msg}")
        else:
            parts.append(f"{cls.toml_section} settings: {msg}")
    return "; ".join(parts)


def as_config_error(exc: BaseException) -> ConfigError | None:
    """``exc`` as one line if it is a configuration mistake: a ConfigError, a settings class's
    ValidationError (a bad value), or a value the environment source could not parse; else
    None (a bug, to be raised as it is)."""
    if isinstance(exc, ConfigError):
        return exc
    if isinstance(exc, ValidationError):
        cls = SETTINGS_CLASSES.get(exc.title)
        return ConfigError(describe(cls, exc)) if cls is not None else None
    if isinstance(exc, SettingsError):  # e.g. 'error parsing value for field "x" from source'
        text = str(exc)
        return ConfigError(f"{text}: {exc.__cause__}" if exc.__cause__ else text)
    return None


@contextlib.contextmanager
def exit_on_config_error(program: str) -> Iterator[None]:
    """Inside: a configuration mistake ends the process with ``program: <one line>`` on stderr
    and EXIT_CODE, not a traceback; anything else is raised as it is."""
    try:
        yield
    except ValueError as exc:
        err = as_config_error(exc)
        if err is None:
            raise
        exit_on(err, program)


def exit_on(exc: ConfigError, program: str) -> NoReturn:
    """Print ``program: <the one line>`` to stderr and exit with EXIT_CODE (no traceback)."""
    print(f"{program}: {exc}", file=sys.stderr)
    raise SystemExit(EXIT_CODE)
