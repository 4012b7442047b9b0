"""A service's niceness applies to all its threads, those it had and those it starts."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from typing import Any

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


def fifo_child(code: str) -> dict[str, Any]:
    """Run ``code`` in a fresh interpreter and read the JSON it prints; skip where SCHED_FIFO
    is not permitted."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    except OSError:
        pytest.skip("SCHED_FIFO not permitted here (needs root, CAP_SYS_NICE or an rtprio limit)")
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60
    ).stdout
    result: dict[str, Any] = json.loads(out)
    return result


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
    r = fifo_child(CALLBACK_CHILD)
    assert r["seen"] == {"0:0": r["other"], "1:2": r["fifo"], "2:0": r["other"]}


IO_CHILD = """
import json, os
from pathlib import Path
from hyperpalm_runtime.priority import set_io_priority, set_realtime_process, thread_ids
from hyperpalm_runtime.testing import loopback_router, peer_settings, wait_for
from hyperpalm_runtime.zenoh_bus import ZenohBus
def threads():
    out = {}
    for t in thread_ids():
        try:
            name = Path(f"/proc/self/task/{t}/comm").read_text().strip()
            out[name] = os.sched_getparam(t).sched_priority
        except OSError:
            pass
    return out
with loopback_router() as endpoint:
    bus = ZenohBus(peer_settings(endpoint))
    got = []
    bus.subscribe_raw("hyperpalm/test/**", lambda key, payload: got.append(payload))
    while not wait_for(lambda: got, timeout_s=0.2):
        bus.put_raw("hyperpalm/test/x", b"x")
    set_realtime_process(1)
    took = set_io_priority(3)
    print(json.dumps({"took": took, "threads": threads()}))
    os._exit(0)  # the router's and the session's threads run SCHED_FIFO: no slow teardown
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="per-thread policy is Linux's")
def test_zenohs_send_and_receive_threads_run_above_the_loop() -> None:
    """A message put in the middle of a burst leaves at once, not when the loop next blocks.
    Guards the thread names too: a Zenoh that renamed its threads would take none."""
    r = fifo_child(IO_CHILD)
    io = {n: p for n, p in r["threads"].items() if n.startswith(("tx-", "rx-"))}
    assert any(n.startswith("tx-") for n in io) and any(n.startswith("rx-") for n in io)
    assert r["took"] >= len(io) >= 2
    assert set(io.values()) == {3}
    assert {p for n, p in r["threads"].items() if n not in io} == {1}


RAISED_CHILD = """
import json, os
from hyperpalm_runtime.priority import raised
def now():
    return os.sched_getscheduler(0), os.sched_getparam(0).sched_priority
seen = {}
with raised(4):
    seen["ordinary, inside"] = now()
os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(2))
with raised(4):
    seen["fifo 2, inside"] = now()
seen["fifo 2, after"] = now()
with raised(1):
    seen["fifo 2, asked 1"] = now()
try:
    with raised(4):
        raise KeyError
except KeyError:
    seen["fifo 2, after an error"] = now()
print(json.dumps({"seen": seen, "fifo": os.SCHED_FIFO, "other": os.SCHED_OTHER}))
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="per-thread policy is Linux's")
def test_raised_lifts_a_real_time_thread_for_a_block_only() -> None:
    r = fifo_child(RAISED_CHILD)
    fifo, other = r["fifo"], r["other"]
    assert r["seen"] == {
        "ordinary, inside": [other, 0],
        "fifo 2, inside": [fifo, 4],
        "fifo 2, after": [fifo, 2],
        "fifo 2, asked 1": [fifo, 2],
        "fifo 2, after an error": [fifo, 2],
    }
