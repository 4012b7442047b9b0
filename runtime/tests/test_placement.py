"""The landmarker gets a CPU of its own: the other loops on the path keep off it."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from hyperpalm_runtime.placement import Core, plan


def test_the_landmarker_takes_the_last_cpu_and_the_path_keeps_off_it() -> None:
    allowed = {0, 1, 2, 3}
    assert plan(Core.LANDMARKER, allowed) == {3}
    assert plan(Core.PATH, allowed) == {0, 1, 2}
    assert plan(Core.ANY, allowed) is None


def test_the_cpus_a_process_was_given_are_the_ones_shared_out() -> None:
    # ``taskset -c 2,5`` or a container's cpuset: the last of those, not of the machine.
    assert plan(Core.LANDMARKER, {2, 5}) == {5}
    assert plan(Core.PATH, {2, 5}) == {2}


def test_one_cpu_pins_nothing() -> None:
    # ``taskset -c 0`` (the bench's --one-core) or a one-CPU container: nothing to keep apart.
    assert plan(Core.LANDMARKER, {0}) is None
    assert plan(Core.PATH, {0}) is None


CHILD = """
import json, os, subprocess, sys, threading
from hyperpalm_runtime.placement import Core, place_process
from hyperpalm_runtime.priority import thread_ids
started = threading.Event(); done = threading.Event()
def idle(): started.set(); done.wait()
threading.Thread(target=idle, daemon=True).start(); started.wait()
cpus = place_process(Core[sys.argv[1]], enabled=sys.argv[2] == "on")
threads = {t: sorted(os.sched_getaffinity(t)) for t in thread_ids()}
later = []
def record(): later.append(sorted(os.sched_getaffinity(0)))
t = threading.Thread(target=record); t.start(); t.join()
child = subprocess.run(
    [sys.executable, "-c", "import os; print(sorted(os.sched_getaffinity(0)))"],
    capture_output=True, text=True, check=True,
).stdout.strip()
print(json.dumps({"cpus": None if cpus is None else sorted(cpus), "threads": threads,
                  "later": later[0], "child": child}))
done.set()
"""


def _run(core: str, enabled: str, cpus: str) -> dict[str, object]:
    out = subprocess.run(
        ["taskset", "-c", cpus, sys.executable, "-c", CHILD, core, enabled],
        capture_output=True, text=True, check=True, timeout=60,
    ).stdout  # fmt: skip
    result: dict[str, object] = json.loads(out)
    return result


def _two_cpus() -> bool:
    try:
        return len(os.sched_getaffinity(0)) >= 2 and (
            subprocess.run(["taskset", "-c", "0", "true"], check=False).returncode == 0
        )
    except (AttributeError, FileNotFoundError):
        return False


needs_two_cpus = pytest.mark.skipif(
    not sys.platform.startswith("linux") or not _two_cpus(),
    reason="needs Linux, taskset and two CPUs",
)


@needs_two_cpus
def test_every_thread_it_had_and_every_thread_and_child_it_starts_run_on_the_plan() -> None:
    r = _run("LANDMARKER", "on", "0,1")
    assert r["cpus"] == [1]
    threads = r["threads"]
    assert isinstance(threads, dict) and len(threads) >= 2
    assert all(cpus == [1] for cpus in threads.values())
    assert r["later"] == [1]
    assert r["child"] == "[1]"
    path = _run("PATH", "on", "0,1")
    assert path["cpus"] == [0] and path["later"] == [0] and path["child"] == "[0]"


@needs_two_cpus
def test_placement_off_leaves_the_process_where_it_was() -> None:
    r = _run("LANDMARKER", "off", "0,1")
    assert r["cpus"] is None
    assert r["later"] == [0, 1] and r["child"] == "[0, 1]"
