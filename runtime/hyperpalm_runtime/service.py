"""The service base class and the loop that runs it.

A service reads its latest inputs, computes and publishes in ``tick()``; it never blocks.
The loop calls ``tick`` at a fixed rate (``rate_hz``) or whenever an input arrives
(``rate_hz = None``), publishes health, and stops cleanly on SIGINT/SIGTERM.
"""

from __future__ import annotations

import abc
import gc
import itertools
import logging
import os
import resource
import signal
import sys
import threading
import time
from collections import deque
from collections.abc import Callable
from typing import ClassVar

from hyperpalm_runtime.bus import Bus
from hyperpalm_runtime.config_errors import exit_on_config_error
from hyperpalm_runtime.params import ParamServer
from hyperpalm_runtime.placement import Core, place_process
from hyperpalm_runtime.priority import (
    renice_process,
    set_callback_priority,
    set_io_priority,
    set_realtime,
    set_realtime_process,
)
from hyperpalm_runtime.rate import LoopStats
from hyperpalm_runtime.settings import HyperpalmSettings, RuntimeSettings
from hyperpalm_schemas import Header, Health, HealthStatus, keys

log = logging.getLogger("hyperpalm.service")
EARLY_TICK_S = 0.001
"""An input this close (plus a recent tick's cost) to a tick_on_input service's next scheduled
tick brings that tick forward instead of adding one, so an input tick never makes the scheduled
tick late, and the input never waits for it."""
TICK_COST_WINDOW = 64
TICK_COST_QUANTILE = 0.9
"""A recent tick's cost: this quantile of the latest TICK_COST_WINDOW ticks' durations."""


class Service(abc.ABC):
    """One HyperPalm node: wiring in ``__init__``, work in ``tick``."""

    name: ClassVar[str]
    rate_hz: ClassVar[float | None] = None
    """Fixed tick rate, or None to tick when an input arrives."""
    idle_period_s: ClassVar[float] = 0.1
    """With rate_hz None: the longest wait between ticks (for timeouts)."""
    tick_on_input: ClassVar[bool] = False
    """With rate_hz set: also tick as soon as an input arrives, so output never waits a period
    (when ``wants_early_tick`` agrees)."""

    live_settings: ClassVar[tuple[str, ...]] = ()
    """Settings that may change while it runs (``keys.PARAMS_SET``); the rest need a restart."""

    def __init__(self, bus: Bus) -> None:
        self.bus = bus
        self._seq = itertools.count(1)  # next() is atomic: headers may be made on two threads
        self.stats = LoopStats()

    def header(self, origin_stamp_ns: int = 0) -> Header:
        """A fresh header: this service as source, the next sequence number."""
        return Header.make(self.name, next(self._seq), origin_stamp_ns)

    @abc.abstractmethod
    def tick(self, now_ns: int) -> None:
        """Read the latest inputs, compute, publish. Must not block."""

    def wants_early_tick(self) -> bool:
        """With tick_on_input: whether the input that just arrived is worth a tick before the
        scheduled one. A service whose inputs mostly repeat what it already obeys says no to
        those, so early ticks follow new information only."""
        return True

    def refuse_settings(self, old: HyperpalmSettings, new: HyperpalmSettings) -> str:
        """Why a live set that its settings model accepts may not apply here ('' if it may):
        e.g. a safety limit that may only tighten while running."""
        return ""

    def current_settings(self) -> HyperpalmSettings | None:
        """The settings in force, served on ``keys.PARAMS``: by convention ``self.settings``
        (None: the service serves none)."""
        s = getattr(self, "settings", None)
        return s if isinstance(s, HyperpalmSettings) else None

    def apply_settings(self, new: HyperpalmSettings) -> None:
        """Take new settings, between two ticks. Override to rebuild what is derived from
        them; ``current_settings()`` must return ``new`` afterwards."""
        vars(self)["settings"] = new

    def health(self) -> tuple[HealthStatus, str]:
        """The service's own view of its health; override to report problems."""
        return HealthStatus.OK, ""

    def close(self) -> None:
        """Release drivers and hardware; called once after the last tick."""

    def child_pids(self) -> list[int]:
        """Processes this service runs as part of its work (a worker, a renderer): their CPU
        counts in its Health ``cpu_s``."""
        return []


def rss_mb() -> float:
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6
    except OSError:
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3


def process_cpu_s(pid: int) -> float:
    """User + system CPU seconds of a live process (0 if it is gone or unreadable)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return 0.0
    # After the command's closing parenthesis: field 3 (state) first, utime 14, stime 15.
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def health_message(service: Service) -> Health:
    status, detail = service.health()
    usage = resource.getrusage(resource.RUSAGE_SELF)
    children_s = sum(process_cpu_s(pid) for pid in service.child_pids())
    return Health(
        header=service.header(),
        service=service.name,
        status=status,
        detail=detail[:500],
        tick_hz=service.stats.rate_hz(),
        ticks=service.stats.ticks,
        late_p50_ms=service.stats.jitter_ms(50.0),
        late_p99_ms=service.stats.jitter_ms(99.0),
        tick_p99_ms=service.stats.duration_ms(99.0),
        malformed=service.bus.malformed,
        published=service.bus.published,
        cpu_s=usage.ru_utime + usage.ru_stime + children_s,
        rss_mb=rss_mb(),
    )


class ServiceRunner:
    """Runs one service until ``stop()``: ticks, health, liveliness, clean shutdown."""

    def __init__(self, service: Service, health_period_s: float = 1.0) -> None:
        self.service = service
        self.health_period_s = health_period_s
        self.params = ParamServer(service)
        self.stop_event = threading.Event()
        self._recent_ticks: deque[float] = deque(maxlen=TICK_COST_WINDOW)
        """The durations of the latest ticks, for ``tick_cost_s``."""

    def stop(self) -> None:
        self.stop_event.set()
        self.service.bus.wake.set()

    def _tick(self) -> None:
        svc = self.service
        self.params.apply_pending()  # a tick boundary: the tick sees old or new settings, whole
        started = time.perf_counter()
        try:
            svc.tick(time.time_ns())
        except Exception:
            log.exception("%s: tick failed", svc.name)
        took = time.perf_counter() - started
        svc.stats.record_duration(took)
        self._recent_ticks.append(took)

    def tick_cost_s(self) -> float:
        """What a tick costs now: the 90th percentile of the latest ``TICK_COST_WINDOW``. One
        tick preempted for 5 ms says nothing of the next; a decaying peak of it held every
        early tick back for a second (the gait's slowest frames waited 5 ms for their tick)."""
        ticks = sorted(self._recent_ticks)
        return ticks[int(TICK_COST_QUANTILE * (len(ticks) - 1))] if ticks else 0.0

    def _wait_until(self, deadline: float) -> None:
        """Sleep to ``deadline``; a tick_on_input service ticks early on each input meanwhile,
        and an input right before the deadline brings the scheduled tick forward to it."""
        svc, wake = self.service, self.service.bus.wake
        while not self.stop_event.is_set():
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return
            if not svc.tick_on_input:
                self.stop_event.wait(remaining)
            elif wake.wait(remaining):
                wake.clear()
                if self.stop_event.is_set() or not svc.wants_early_tick():
                    continue
                if deadline - time.monotonic() <= EARLY_TICK_S + self.tick_cost_s():
                    return  # an extra tick now could make the scheduled one late: run it now
                self._tick()

    def run(self) -> None:
        svc, bus = self.service, self.service.bus
        bus.declare_token(keys.alive_key(bus.robot, svc.name))
        self.params.declare()
        next_health = time.monotonic()
        period = 1.0 / svc.rate_hz if svc.rate_hz else None
        deadline = time.monotonic()
        try:
            while not self.stop_event.is_set():
                now = time.monotonic()
                if now >= next_health:
                    bus.publish(keys.HEALTH, health_message(svc), service=svc.name)
                    next_health = now + self.health_period_s
                if period is not None:
                    deadline += period
                    if deadline < now - period:  # fell behind by over a period: resync
                        deadline = now + period
                    self._wait_until(deadline)
                    if self.stop_event.is_set():
                        break
                    svc.stats.record(max(0.0, time.monotonic() - deadline))  # early: on time
                else:
                    bus.wake.wait(min(svc.idle_period_s, max(0.0, next_health - now)))
                    bus.wake.clear()
                    svc.stats.record(0.0)
                self._tick()
        finally:
            svc.close()


def _program() -> str:
    """``hyperpalm-gesture`` for ``python -m hyperpalm_gesture``."""
    spec = getattr(sys.modules.get("__main__"), "__spec__", None)
    name = (
        spec.name.removesuffix(".__main__") if spec is not None else os.path.basename(sys.argv[0])
    )
    return name.replace("_", "-")


def run_service(
    build: Callable[[Bus], Service],
    settings: RuntimeSettings | None = None,
    realtime_priority: int = 0,
    nice: int = 0,
    core: Core = Core.ANY,
    io_priority: int = 0,
) -> None:
    """Entry point for ``python -m hyperpalm_<service>``: open Zenoh, run, close on a signal.

    ``realtime_priority`` > 0 asks for SCHED_FIFO where permitted, for every thread of the
    process: the loop, Zenoh's, the bus callbacks' (as they start, ``priority.py``) and the
    ones the service built (a driver's grab thread, a worker, a library's graph such as
    MediaPipe's), once it is built. An ordinary thread in a real-time process would make the
    loop wait whenever it is preempted holding the GIL. Work that must not run at real-time
    priority (the sim's renderer) runs in a child process, started ordinary while the service
    builds.
    Zenoh's transmit and receive threads run one step above the loop (or at ``io_priority``,
    for a loop that raises itself above its own priority), so what the loop puts leaves at once
    instead of when the loop next blocks.
    ``nice`` is added to the niceness of every thread the process has or starts (negative where
    permitted), before Zenoh opens, so a service's ordinary threads yield to, or are preferred
    over, the other ordinary work on the machine (a browser, say).
    ``core`` says which CPUs the process's threads, and the threads and children it starts,
    run on (``placement.py``; the ``cpu_placement`` setting turns it off), set before Zenoh
    opens.
    A configuration mistake (in either settings, or one the service's constructor finds) ends
    the process with one line naming the setting and exit code 2.
    """
    from hyperpalm_runtime.zenoh_bus import ZenohBus

    program = _program()
    with exit_on_config_error(program):
        settings = settings or RuntimeSettings()
    logging.basicConfig(
        level=settings.log_level.upper(),
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
    )
    # Zenoh callbacks and the loop share the GIL: hand it over sooner than CPython's 5 ms.
    sys.setswitchinterval(settings.switch_interval_ms / 1e3)
    cpus = place_process(core, settings.cpu_placement == "auto")
    if nice:
        now = renice_process(nice)
        if now is not None:
            log.info("%s: niceness %d", program, now)
    priority = realtime_priority if settings.realtime else 0
    # Zenoh's threads (started by the session) inherit the policy: the commands a real-time
    # loop reads must not wait behind ordinary work in the callbacks that decode them.
    rt = priority > 0 and set_realtime(priority)
    if rt:
        set_callback_priority(priority)
    bus = ZenohBus(settings)
    if rt:
        set_realtime(0)  # what the service builds starts ordinary: child processes stay so
    try:
        with exit_on_config_error(program):
            service = build(bus)
    except SystemExit:
        bus.close()
        raise
    runner = ServiceRunner(service, settings.health_period_s)
    # What start-up built (models, drivers, imports) lives as long as the process: keep the
    # cyclic collector from walking it again, so its pauses stay short inside the loop.
    gc.collect()
    gc.freeze()
    io = 0
    if rt:
        set_realtime_process(priority)
        io = io_priority or priority + 1
        set_io_priority(io)
    log.info(
        "%s: loop %s",
        runner.service.name,
        f"SCHED_FIFO {priority}, Zenoh's I/O {io}" if rt else "ordinary",
    )
    if cpus is not None:
        log.info("%s: on CPU %s (%s)", program, ",".join(map(str, sorted(cpus))), core.value)

    def on_signal(_sig: int, _frame: object) -> None:
        runner.stop()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    log.info("%s running on robot %r", runner.service.name, settings.robot)
    try:
        runner.run()
    finally:
        bus.close()
        log.info("%s stopped", runner.service.name)
