"""Which CPUs a service's threads run on: one CPU kept for the hand landmarker.

MediaPipe's landmarker is one long burst of work a frame (12-13 ms on the bench machine),
at the lowest real-time priority on the path so that every short loop (the gait, the servo
bridge, the camera) can preempt it. Left to the scheduler on two shared CPUs, those
preemptions and the moves between CPUs made each landmarker call take 1.4-1.5 times as long as
the same landmarker alone, and end to end p99 reach 34-52 ms (docs/benchmark.md, "A CPU for
the landmarker"). With ``cpu_placement = "auto"`` and at least two CPUs allowed, the
landmarker's service runs on the last allowed CPU and the camera, the gait and the servo
bridge keep off it. The stages that wait for the landmarks (pose, then modes) go where the
scheduler puts them, the landmarker's CPU included: they work once the landmarks are out, when
it is free, and pinned there or off it each hand-off cost them more (modes 1.5-2.1 ms at the
median, against 1.0-1.1 free). So do the services off the path (the console, the robot
camera) and the tools. With one CPU allowed (``taskset -c 0``, a small container) nothing is
pinned.
"""

from __future__ import annotations

import enum
import logging
import os

from hyperpalm_runtime.priority import thread_ids

log = logging.getLogger("hyperpalm.placement")


class Core(enum.Enum):
    """Where a service's threads belong."""

    ANY = "any"
    """Wherever the scheduler puts them: pose and modes, the console, the tools, the
    transport floor's relays."""
    PATH = "path"
    """A loop on the camera-to-joints path: every allowed CPU but the landmarker's."""
    LANDMARKER = "landmarker"
    """The hand landmarker's service: the last allowed CPU."""


def allowed_cpus() -> set[int]:
    """The CPUs this process may run on (its affinity; ``os.cpu_count()`` where unknown)."""
    try:
        return set(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return set(range(os.cpu_count() or 1))


def plan(core: Core, allowed: set[int]) -> set[int] | None:
    """The CPUs for a service of ``core`` among ``allowed``; None: leave it as it is."""
    if core is Core.ANY or len(allowed) < 2:
        return None
    landmarker = max(allowed)
    return {landmarker} if core is Core.LANDMARKER else allowed - {landmarker}


def pin_process(cpus: set[int]) -> int:
    """Every thread of the process (and, by inheritance, every thread and child it starts
    later) on ``cpus``; how many threads took it (0 where refused or not supported)."""
    if not hasattr(os, "sched_setaffinity"):
        return 0
    done = 0
    for tid in thread_ids():
        try:
            os.sched_setaffinity(tid, cpus)
        except ProcessLookupError:  # the thread ended meanwhile
            continue
        except OSError as exc:
            log.info("CPU affinity %s refused for thread %d (%s)", sorted(cpus), tid, exc)
            return done
        done += 1
    return done


def place_process(core: Core, enabled: bool = True) -> set[int] | None:
    """Pin the process as ``plan`` says when ``enabled``; the CPUs it now runs on, or None if
    it was left where it was."""
    cpus = plan(core, allowed_cpus()) if enabled else None
    if cpus is None or pin_process(cpus) == 0:
        return None
    return cpus
