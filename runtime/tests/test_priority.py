"""A service's niceness applies to all its threads, those it had and those it starts."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

CHILD = """
import json, os, threading
from hyperpalm_runtime.priority import renice_process, thread_ids
started = threading.Event(); done = threading.Event()
def idle(): started.set(); done.wait()
threading.Thread(target=idle, daemon=True).start(); started.wait()
before = {t: os.getpriority(os.PRIO_PROCESS, t) for t in thread_ids()}
main_after = renice_process(3)
later = []
def record(): later.append(os.getpriority(os.PRIO_PROCESS, 0))
t = threading.Thread(target=record); t.start(); t.join()
after = {t: os.getpriority(os.PRIO_PROCESS, t) for t in thread_ids()}
r = {"before": before, "after": after, "main": main_after, "later": later, "pid": os.getpid()}
print(json.dumps(r))
done.set()
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="per-thread niceness is Linux's")
def test_renice_moves_every_thread_and_threads_started_later_inherit() -> None:
    out = subprocess.run(
        [sys.executable, "-c", CHILD], capture_output=True, text=True, check=True, timeout=60
    ).stdout
    r = json.loads(out)
    assert len(r["before"]) >= 2
    for tid, nice in r["before"].items():
        assert r["after"][tid] == min(19, nice + 3), tid
    main = r["before"][str(r["pid"])]
    assert r["main"] == min(19, main + 3)
    assert r["later"] == [min(19, main + 3)]


FIFO_CHILD = """
import json, os, threading
from hyperpalm_runtime.priority import set_realtime_process, thread_ids
started = threading.Event(); done = threading.Event()
def idle(): started.set(); done.wait()
threading.Thread(target=idle, daemon=True).start(); started.wait()
took = set_realtime_process(1)
policies = [os.sched_getscheduler(t) for t in thread_ids()]
print(json.dumps({"took": took, "policies": policies, "fifo": os.SCHED_FIFO}))
done.set()
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="per-thread policy is Linux's")
def test_realtime_for_the_process_reaches_threads_it_had_already() -> None:
    out = subprocess.run(
        [sys.executable, "-c", FIFO_CHILD], capture_output=True, text=True, check=True, timeout=60
    ).stdout
    r = json.loads(out)
    if r["took"] == 0:
        pytest.skip("SCHED_FIFO not permitted here (needs root, CAP_SYS_NICE or an rtprio limit)")
    assert r["took"] == len(r["policies"]) >= 2
    assert set(r["policies"]) == {r["fifo"]}


CALLBACK_CHILD = """
import json, os, threading, time
from hyperpalm_runtime.priority import set_callback_priority
from hyperpalm_runtime.testing import loopback_router, peer_settings, wait_for
from hyperpalm_runtime.zenoh_bus import ZenohBus
seen = {}
def handler(key, payload):
    seen.setdefault(payload.decode(), os.sched_getscheduler(0))
with loopback_router() as endpoint:
    bus = ZenohBus(peer_settings(endpoint))
    bus.subscribe_raw("hyperpalm/test/**", handler)
    for priority in (0, 2, 0):
        set_callback_priority(priority)
        tag = f"{len(seen)}:{priority}"
        while not wait_for(lambda: tag in seen, timeout_s=0.2):
            bus.put_raw("hyperpalm/test/x", tag.encode())
    bus.close()
print(json.dumps({"seen": seen, "fifo": os.SCHED_FIFO, "other": os.SCHED_OTHER}))
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="per-thread policy is Linux's")
def test_bus_callbacks_run_at_the_priority_set_for_them_however_zenoh_started_their_thread() -> (
    None
):
    """Zenoh starts an ordinary Python thread per callback; in a real-time service an ordinary
    thread holding the GIL would make the loop wait (priority inversion)."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    except OSError:
        pytest.skip("SCHED_FIFO not permitted here (needs root, CAP_SYS_NICE or an rtprio limit)")
    out = subprocess.run(
        [sys.executable, "-c", CALLBACK_CHILD],
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    ).stdout
    r = json.loads(out)
    assert r["seen"] == {"0:0": r["other"], "1:2": r["fifo"], "2:0": r["other"]}
