"""Ordinary (CFS) priority of a whole service process: its niceness, every thread at once.

On Linux niceness belongs to each thread, and a thread starts with its creator's. Imports made
before a service starts (numpy, onnxruntime, MediaPipe) may already have started threads, so
``renice_process`` walks ``/proc/self/task`` rather than calling ``os.nice`` on one thread.
SCHED_FIFO threads ignore niceness; it orders the ordinary ones against each other.

A real-time service must have no ordinary thread that takes the GIL: when such a thread is
preempted by ordinary work (a browser, a busy process) while it holds the GIL, the real-time loop
waits for it, for as long as the scheduler keeps it off the CPU (priority inversion through the
GIL). Zenoh runs each Python callback on a thread of its own that it starts on demand, ordinary,
so every bus callback calls ``adopt_callback_priority`` first.

Zenoh sends and receives on threads of its own (``tx-N``, ``rx-N``, started with the session's
first link). At the loop's own priority they wait, on a CPU the loop has to itself, until the
loop next blocks: a message put in the middle of a burst leaves at its end. ``set_io_priority``
puts them one step above the loop (``run_service`` does), so a put message leaves at once.
"""

from __future__ import annotations

import logging
import os
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

log = logging.getLogger("hyperpalm.priority")

_callback_priority = 0
_adopted = threading.local()


def set_callback_priority(priority: int) -> None:
    """The SCHED_FIFO priority every bus callback thread takes on its next call (0: ordinary)."""
    global _callback_priority
    _callback_priority = priority


def adopt_callback_priority() -> None:
    """Give the calling thread the process's callback priority, once per thread and change
    (a thread-local read on every later call)."""
    wanted = _callback_priority
    if getattr(_adopted, "priority", 0) == wanted:
        return
    _adopted.priority = wanted
    set_realtime(wanted)


def set_realtime(priority: int) -> bool:
    """SCHED_FIFO at ``priority`` for the calling thread (0: back to ordinary); False if refused."""
    try:
        policy = os.SCHED_FIFO if priority > 0 else os.SCHED_OTHER
        os.sched_setscheduler(0, policy, os.sched_param(priority))
    except (AttributeError, OSError) as exc:  # not Linux, or no CAP_SYS_NICE / rtprio limit
        log.info("SCHED_FIFO %d refused (%s); running at ordinary priority", priority, exc)
        return False
    return True


def thread_ids() -> list[int]:
    """This process's threads (just the caller's where ``/proc`` is missing)."""
    try:
        return sorted(int(p.name) for p in Path("/proc/self/task").iterdir())
    except (OSError, ValueError):
        return [0]


def renice_process(increment: int) -> int | None:
    """Add ``increment`` to the niceness of every thread (as ``nice -n`` does to a command, and
    clamped to -20..19); the main thread's new niceness, or None if refused (lowering it needs
    root or CAP_SYS_NICE, or an RLIMIT_NICE) or not supported here."""
    if increment == 0:
        return os.getpriority(os.PRIO_PROCESS, 0) if hasattr(os, "getpriority") else 0
    if not hasattr(os, "setpriority"):
        return None
    result: int | None = None
    for tid in thread_ids():
        try:
            old = os.getpriority(os.PRIO_PROCESS, tid)
            new = max(-20, min(19, old + increment))
            os.setpriority(os.PRIO_PROCESS, tid, new)
        except ProcessLookupError:  # the thread ended meanwhile
            continue
        except OSError as exc:
            log.info("niceness %+d refused (%s); running at the niceness inherited", increment, exc)
            return None
        if tid in (0, os.getpid()):
            result = new
    return result if result is not None else os.getpriority(os.PRIO_PROCESS, 0)


def set_realtime_process(priority: int, only: tuple[str, ...] = ()) -> int:
    """SCHED_FIFO at ``priority`` for every thread of the process (or those whose name starts
    with one of ``only``); how many took it."""
    done = 0
    for tid in thread_ids():
        if only and not _thread_name(tid).startswith(only):
            continue
        try:
            os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(priority))
        except ProcessLookupError:
            continue
        except (AttributeError, OSError) as exc:
            log.info("SCHED_FIFO %d refused for thread %d (%s)", priority, tid, exc)
            return done
        done += 1
    return done


def _thread_name(tid: int) -> str:
    try:
        return Path(f"/proc/self/task/{tid}/comm").read_text().strip()
    except OSError:  # the thread ended meanwhile, or no /proc
        return ""


ZENOH_IO_THREADS = ("tx-", "rx-")
"""How Zenoh (1.x) names the threads of its transmit and receive runtimes."""


def set_io_priority(priority: int) -> int:
    """SCHED_FIFO at ``priority`` for this process's Zenoh transmit and receive threads; how
    many took it. Threads the runtimes start later inherit their creator's policy."""
    return set_realtime_process(priority, only=ZENOH_IO_THREADS)


@contextmanager
def raised(priority: int) -> Iterator[None]:
    """The calling thread at SCHED_FIFO ``priority`` inside the block, if it runs SCHED_FIFO
    below that already (an ordinary thread stays ordinary: nothing to order it against)."""
    try:
        before = os.sched_getparam(0).sched_priority
        fifo = os.sched_getscheduler(0) == os.SCHED_FIFO
    except (AttributeError, OSError):
        fifo = False
    if not fifo or before >= priority:
        yield
        return
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except OSError:  # the rtprio limit is lower than the priority asked for
        yield
        return
    try:
        yield
    finally:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(before))
