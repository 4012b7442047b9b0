"""Attacks and faults on the real robot-side processes (gait, servo bridge in MuJoCo) while two
busy processes load both cores: a future stamp, a flood for the lease, a restart or reset under
a commander that never stops, and a frozen gait. Each failed before the safety work."""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from rig import Rig, rig
from scenarios import stepping_at, wait_walking

from hyperpalm_runtime.testing import wait_for
from hyperpalm_schemas import BodyCommand, EStop, EStopReset, Header, JointTargets, keys, now_ns

pytestmark = [pytest.mark.integration, pytest.mark.slow]
ENV = {"HYPERPALM_SERVO_BRIDGE_DRIVER": "sim"}
HOUR_NS = 3_600 * 10**9


@pytest.fixture
def cpu_load() -> Iterator[None]:
    """Two busy processes, one per core: users' machines are never idle."""
    procs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(2)]
    try:
        yield
    finally:
        for p in procs:
            p.kill()
            p.wait()


class Operator:
    """A commander at 50 Hz that never lowers its hand: motion commands, never a stop (unless
    told), as a modes service without the interlock would send."""

    def __init__(self, r: Rig, source: str = "operator") -> None:
        self.r, self.source, self.vx, self.stop = r, source, 0.15, False
        self.seq = 0
        self._quit = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self._thread.start()

    def _loop(self) -> None:
        while not self._quit.wait(0.02):
            self.seq += 1
            cmd = BodyCommand(
                header=Header.make(self.source, self.seq),
                ttl_ms=200,
                stop=self.stop,
                vx_mps=0.0 if self.stop else self.vx,
            )
            self.r.operator_bus.publish(keys.BODY_COMMAND, cmd)

    def engage(self, stop_s: float = 0.5) -> None:
        """A stop first (what arms the gait once the robot is ready), then motion again."""
        self.stop = True
        time.sleep(stop_s)
        self.stop = False

    def close(self) -> None:
        self._quit.set()
        self._thread.join(2)


@pytest.fixture
def robot(tmp_path: Path, cpu_load: None) -> Iterator[tuple[Rig, Operator]]:
    with rig(("gait", "servo_bridge"), ENV, tmp_path / "attacks.log") as r:
        op = Operator(r)
        try:
            assert wait_for(lambda: _ready(r), timeout_s=60), r.safety.last(keys.SAFETY_STATE)
            op.engage()
            wait_walking(r, timeout_s=60)
            yield r, op
        finally:
            op.close()


def _ready(r: Rig) -> bool:
    last = r.safety.last(keys.SAFETY_STATE)
    return last is not None and last[1].ready


def _walks_within(r: Rig, seconds: float) -> bool:
    """Whether the body travels over 5 cm in the next ``seconds`` (the walk is 0.15 m/s; the
    legs' stand-up and balance corrections move the joints, not the body)."""
    t0 = time.time_ns()
    time.sleep(seconds)
    p = np.array([b.position_m for _, b in r.robot.since(keys.BODY_STATE, t0)])
    return len(p) > 3 and bool(np.linalg.norm(p[:, :2] - p[0, :2], axis=1).max() > 0.05)


def test_a_reset_under_a_hand_held_open_never_restarts_the_walk(
    robot: tuple[Rig, Operator],
) -> None:
    r, op = robot
    r.operator_bus.publish(keys.ESTOP, EStop(header=Header.make("pendant", 1), reason="test"))
    assert wait_for(lambda: (s := r.safety.last(keys.SAFETY_STATE)) and s[1].estopped, 5)
    time.sleep(1.0)
    latch = r.safety.last(keys.SAFETY_STATE)[1].latch_id
    reset = EStopReset(header=Header.make("console", 1), confirm=True, latch_id=latch)
    assert wait_for(
        lambda: (
            r.operator_bus.publish(keys.ESTOP_RESET, reset)
            or not r.safety.last(keys.SAFETY_STATE)[1].estopped
        ),
        10,
    )
    # The robot stands back up through the ramp, then stays standing: no trot, for 5 s.
    assert wait_for(lambda: _ready(r), timeout_s=30)
    assert not _walks_within(r, 5.0)
    op.engage()  # a fresh operator intent: a stop, then motion
    wait_walking(r, timeout_s=30)


def test_a_gait_killed_and_restarted_stands_up_and_waits_for_the_operator(
    robot: tuple[Rig, Operator],
) -> None:
    r, op = robot
    r.kill("gait")
    time.sleep(2.0)
    r.restart("gait")
    assert wait_for(lambda: _ready(r), timeout_s=60)
    assert not _walks_within(r, 4.0)
    tilt = max(
        max(abs(b.euler_deg[0]), abs(b.euler_deg[1]))
        for _, b in r.robot.since(keys.BODY_STATE, time.time_ns() - int(8e9))
    )
    assert tilt < 20.0, tilt
    op.engage()
    wait_walking(r, timeout_s=30)


def test_a_frozen_gait_does_not_resume_walking_on_its_own(robot: tuple[Rig, Operator]) -> None:
    r, _op = robot
    r.kill("gait", signal.SIGSTOP)
    time.sleep(2.2)
    r.kill("gait", signal.SIGCONT)
    time.sleep(1.0)
    assert not _walks_within(r, 4.0)


def test_a_future_stamped_command_neither_moves_the_robot_nor_locks_out_the_operator(
    robot: tuple[Rig, Operator],
) -> None:
    r, op = robot
    op.stop = True
    time.sleep(1.0)
    forged = BodyCommand(
        header=Header(source="operator", seq=10**9, stamp_ns=now_ns() + HOUR_NS),
        ttl_ms=2000,
        vx_mps=0.3,
    )
    for _ in range(5):
        r.operator_bus.publish(keys.BODY_COMMAND, forged)
    assert not _walks_within(r, 2.0), "the forged command walked the robot"
    op.stop = False  # the operator's own commands still count at once
    wait_walking(r, timeout_s=10)


def test_a_flood_from_a_second_commander_never_takes_the_lease(
    robot: tuple[Rig, Operator],
) -> None:
    r, _op = robot
    hips = np.zeros(12)
    hips[[0, 3, 6, 9]] = 0.6
    bus = r.robot_bus  # on the robot's own router, as a compromised robot process would be
    sent, t_end = 0, time.monotonic() + 6.0
    while time.monotonic() < t_end:
        bus.publish(
            keys.JOINT_TARGETS,
            JointTargets(
                header=Header.make("intruder", sent + 1),
                positions_rad=list(hips),
                commander="intruder",
            ),
        )
        sent += 1
    holders = {s.lease_holder for _, s in r.safety.since(keys.SAFETY_STATE, 0)}
    assert "intruder" not in holders, (sent, holders)
    assert stepping_at(r, time.time_ns() - int(1e9)), "the gait kept walking the robot"
    assert sent > 5_000
