"""Real-time scheduling permission and free shared memory."""

from __future__ import annotations

import os
import resource

from hyperpalm_tools.doctor import Finding, fail, ok, warn

SHM_FAIL_MB = 32.0
"""Below this, a few colour and depth frames do not fit in Zenoh's shared memory."""
SHM_WARN_MB = 128.0


def check_realtime(priority: int = 10) -> Finding:
    """Whether this process may take SCHED_FIFO (the gait, servo bridge, pose and modes loops
    ask for it; refused, they run at ordinary priority with more jitter)."""
    soft, hard = resource.getrlimit(resource.RLIMIT_RTPRIO)
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (AttributeError, OSError) as exc:
        why = getattr(exc, "strerror", None) or exc
        return warn(
            "realtime",
            f"SCHED_FIFO {priority} refused ({why}; RLIMIT_RTPRIO {soft}/{hard}): "
            "loops run at ordinary priority; allow it with `ulimit -r 90` / limits.conf "
            "rtprio, or cap_add SYS_NICE and ulimits rtprio in compose",
        )
    os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    return ok("realtime", f"SCHED_FIFO {priority} allowed (RLIMIT_RTPRIO {soft}/{hard})")


def check_shared_memory(path: str = "/dev/shm") -> Finding:
    try:
        st = os.statvfs(path)
    except OSError as exc:
        return fail("shared memory", f"{path}: {exc.strerror or exc}")
    free_mb = st.f_bavail * st.f_frsize / 1e6
    text = f"{free_mb:.0f} MB free in {path}"
    fix = "free it, or give the container more (compose: ipc: host; docker run --shm-size)"
    if free_mb < SHM_FAIL_MB:
        return fail("shared memory", f"{text}: under {SHM_FAIL_MB:.0f} MB; {fix}")
    if free_mb < SHM_WARN_MB:
        return warn("shared memory", f"{text}: under {SHM_WARN_MB:.0f} MB; {fix}")
    return ok("shared memory", text)
