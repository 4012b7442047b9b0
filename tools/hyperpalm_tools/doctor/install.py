"""Installed packages, the hand model bundle, and the configuration every service will read."""

from __future__ import annotations

import importlib.metadata
import os
import re
import tomllib

from hyperpalm_runtime import manifest
from hyperpalm_runtime.config_errors import as_config_error, config_file, did_you_mean
from hyperpalm_tools.doctor import Finding, fail, ok, warn

OPENCV_DISTRIBUTIONS = (
    "opencv-python",
    "opencv-python-headless",
    "opencv-contrib-python",
    "opencv-contrib-python-headless",
)
"""Each ships its own cv2; two in one environment overwrite each other's files."""


def _requirement_name(req: str) -> str | None:
    """The distribution a requirement names, or None if it applies only to an extra."""
    if "extra ==" in req:
        return None
    match = re.match(r"[A-Za-z0-9._-]+", req.strip())
    return match.group(0) if match else None


def _installed(name: str) -> bool:
    try:
        importlib.metadata.distribution(name)
    except importlib.metadata.PackageNotFoundError:
        return False
    return True


def check_packages() -> list[Finding]:
    """Every HyperPalm distribution here has its dependencies; every service is runnable; one
    OpenCV."""
    dists = sorted(
        {
            str(d.metadata["Name"])
            for d in importlib.metadata.distributions()
            if str(d.metadata["Name"] or "").startswith("hyperpalm-")
        }
    )
    if not dists:
        return [fail("packages", "no hyperpalm package is installed: run `make install`")]
    missing = sorted(
        {
            f"{name} (for {dist})"
            for dist in dists
            for req in importlib.metadata.distribution(dist).requires or []
            if (name := _requirement_name(req)) is not None and not _installed(name)
        }
    )
    found: list[Finding] = []
    if missing:
        found.append(fail("packages", f"missing {', '.join(missing)}: run `make install`"))
    try:
        services = manifest.installed()
    except Exception as exc:  # a manifest that does not load is an install problem
        return [*found, fail("packages", f"service manifests do not load: {exc}")]
    broken = [m.name for m in services if not m.runnable()]
    if broken:
        found.append(fail("packages", f"not runnable: {', '.join(broken)}: reinstall them"))
    opencv = [d for d in OPENCV_DISTRIBUTIONS if _installed(d)]
    if len(opencv) > 1:
        found.append(
            warn("packages", f"{' and '.join(opencv)} both install cv2: keep one (pip uninstall)")
        )
    if not found:
        names = ", ".join(m.name for m in services) or "none"
        found.append(ok("packages", f"{len(dists)} hyperpalm packages; services: {names}"))
    return found


def check_configuration(environ: dict[str, str] | None = None) -> list[Finding]:
    """The runtime's and every installed service's settings, read as each will read them; a
    config-file table that names no service here is a warn (it may be for the other machine)."""
    from hyperpalm_runtime.settings import HyperpalmSettings, RuntimeSettings

    env = dict(os.environ if environ is None else environ)
    found: list[Finding] = []
    tables = ["runtime"]
    try:
        classes: list[tuple[str, type[HyperpalmSettings]]] = [("runtime", RuntimeSettings)]
        for m in manifest.installed():
            cls = m.settings_class()
            classes.append((m.name, cls))
            tables.append(cls.toml_section)
    except Exception as exc:
        return [fail("configuration", f"settings classes do not load: {exc}")]
    for name, cls in classes:
        try:
            cls()
        except ValueError as exc:
            err = as_config_error(exc)
            if err is None:
                raise
            found.append(fail("configuration", f"{name}: {err}"))
    try:
        path = config_file(env)
    except ValueError as exc:
        return found or [fail("configuration", str(exc))]
    if path is not None:
        try:
            data = tomllib.loads(path.read_text())
        except (OSError, tomllib.TOMLDecodeError):
            data = {}  # the settings themselves reported it
        for table in data:
            if table not in tables and isinstance(data[table], dict):
                found.append(
                    warn(
                        "configuration",
                        f"[{table}] in {path} names no service installed here"
                        + did_you_mean(table, tables),
                    )
                )
    if not found:
        where = f" and {path}" if path else ""
        found.append(
            ok("configuration", f"{len(classes)} settings read from the environment{where}")
        )
    return found
