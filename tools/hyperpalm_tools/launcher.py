"""Start HyperPalm services as separate processes, prefix their logs, stop them together."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from functools import cache
from typing import IO, TYPE_CHECKING

if TYPE_CHECKING:
    from hyperpalm_runtime.manifest import ServiceManifest

PROFILE_NAMES = ("operator", "robot", "demo")


@cache
def services() -> tuple[ServiceManifest, ...]:
    """Every service installed here, from its manifest (read once, on first use: commands that
    start no service, such as ``hyperpalm router``, never pay for it)."""
    from hyperpalm_runtime import manifest

    return manifest.installed()


def by_name() -> dict[str, ServiceManifest]:
    return {s.name: s for s in services()}


def profile(name: str) -> tuple[str, ...]:
    """The services a profile starts: one side's, or the demo's (both sides, simulated)."""
    if name == "demo":
        return tuple(s.name for s in services() if s.in_demo)
    return tuple(s.name for s in services() if s.side == name)


def installed(spec: ServiceManifest) -> bool:
    """Whether the service's package (with a runnable module) is installed here."""
    return spec.runnable()


def check_settings(names: list[str]) -> None:
    """Read the runtime's and each named service's settings as its process will (from this
    environment): a mistake stops the launch with one ConfigError naming the service, instead of
    one child exiting while the others run on."""
    from hyperpalm_runtime.config_errors import ConfigError, as_config_error
    from hyperpalm_runtime.settings import RuntimeSettings

    RuntimeSettings()
    for name in names:
        spec = by_name().get(name)
        if spec is None or not installed(spec):
            continue
        try:
            spec.settings_class()()
        except ValueError as exc:
            err = as_config_error(exc)
            if err is None:
                raise
            raise ConfigError(f"{name}: {err}") from exc


def port_open(host: str, port: int, timeout: float = 0.2) -> bool:
    with socket.socket() as s:
        s.settimeout(timeout)
        return s.connect_ex((host, port)) == 0


class Launcher:
    """A set of child processes whose output is merged, line by line, with a name prefix."""

    def __init__(self, env: dict[str, str] | None = None, out: IO[str] | None = None) -> None:
        self.env = {**os.environ, **(env or {})}
        self.out = out or sys.stdout
        self.procs: dict[str, subprocess.Popen[str]] = {}
        self._lock = threading.Lock()

    def start(self, name: str, argv: list[str]) -> subprocess.Popen[str]:
        proc = subprocess.Popen(
            argv,
            env=self.env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            text=True,
            bufsize=1,
            start_new_session=True,
        )
        self.procs[name] = proc
        threading.Thread(target=self._pump, args=(name, proc), daemon=True).start()
        return proc

    def start_service(self, spec: ServiceManifest) -> subprocess.Popen[str]:
        return self.start(spec.name, [sys.executable, "-m", spec.module])

    def _pump(self, name: str, proc: subprocess.Popen[str]) -> None:
        assert proc.stdout is not None
        width = max((len(n) for n in by_name()), default=6) + 1
        for line in proc.stdout:
            with self._lock:
                self.out.write(f"{name:<{width}}| {line}")
                self.out.flush()

    def dead(self) -> dict[str, int]:
        """Children that have exited, with their exit codes."""
        return {n: p.returncode for n, p in self.procs.items() if p.poll() is not None}

    def stop(self, timeout_s: float = 8.0) -> None:
        """SIGTERM the services and wait; then the router; SIGKILL whatever outlives the timeout."""
        services = [n for n in self.procs if n != "router"]
        self.terminate(services, timeout_s)
        if "router" in self.procs:
            self.terminate(["router"], timeout_s)

    def terminate(self, names: list[str], timeout_s: float = 8.0) -> None:
        """SIGTERM these children and wait; SIGKILL whichever outlives the timeout."""
        for name in names:
            if self.procs[name].poll() is None:
                _signal_group(self.procs[name], signal.SIGTERM)
        deadline = time.monotonic() + timeout_s
        for name in names:
            proc = self.procs[name]
            try:
                proc.wait(max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                self.out.write(f"{name} did not stop in {timeout_s:.0f} s; killing it\n")
                _signal_group(proc, signal.SIGKILL)
                proc.wait()


def _signal_group(proc: subprocess.Popen[str], sig: int) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, sig)
