"""Attacks and faults on the real robot-side processes (gait, servo bridge in MuJoCo), each a
function that returns what it measured; test_attacks.py asserts on them, and

    python tests/faults/attacks.py [--load 2]

prints them as the table in docs/faults.md, with ``--load`` busy processes beside the rig.
"""

from __future__ import annotations

import argparse
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from rig import Rig, rig
from scenarios import wait_walking

from hyperpalm_runtime.testing import wait_for
from hyperpalm_schemas import (
    BodyCommand,
    EStop,
    EStopReset,
    Header,
    JointTargets,
    keys,
    now_ns,
)

ENV = {"HYPERPALM_SERVO_BRIDGE_DRIVER": "sim"}
HOUR_NS = 3_600 * 10**9
TRAVEL_M = 0.05
"""Body travel that counts as walking: the trot covers 0.15 m/s; standing up and the balance
corrections move the joints, not the body."""
MAX_TILT_DEG = 20.0
"""Roll or pitch that counts as tipping: walking and standing up stay under 10°."""


@contextmanager
def cpu_load(n: int) -> Iterator[None]:
    """``n`` busy processes: users' machines are never idle."""
    procs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]
    try:
        yield
    finally:
        for p in procs:
            p.kill()
            p.wait()


class Operator:
    """A commander at 50 Hz that never lowers its hand: motion commands and never a stop
    (unless told), as a modes service without its interlock would send."""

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

    def engage(self, stop_s: float = 0.5, timeout_s: float = 30.0) -> None:
        """Stops until the bridge says the gait obeys motion again (a stop is what arms it
        once the robot is ready; modes does the same), then motion again."""
        self.stop = True
        time.sleep(stop_s)

        def armed() -> bool:
            last = self.r.safety.last(keys.SAFETY_STATE)
            return last is not None and last[1].ready and last[1].commander_armed

        wait_for(armed, timeout_s=timeout_s)
        self.stop = False

    def close(self) -> None:
        self._quit.set()
        self._thread.join(2)


@contextmanager
def walking_robot(log: Path) -> Iterator[tuple[Rig, Operator]]:
    """Gait and bridge (sim) behind the rig's routers, walking at 0.15 m/s."""
    with rig(("gait", "servo_bridge"), ENV, log) as r:
        op = Operator(r)
        try:
            assert wait_for(lambda: ready(r), timeout_s=60), r.safety.last(keys.SAFETY_STATE)
            op.engage()
            wait_walking(r, timeout_s=60)
            yield r, op
        finally:
            op.close()


def ready(r: Rig) -> bool:
    last = r.safety.last(keys.SAFETY_STATE)
    return last is not None and last[1].ready


def travel_m(r: Rig, seconds: float) -> float:
    """How far the body travels over the next ``seconds``."""
    t0 = time.time_ns()
    time.sleep(seconds)
    p = np.array([b.position_m for _, b in r.robot.since(keys.BODY_STATE, t0)])
    return float(np.linalg.norm(p[:, :2] - p[0, :2], axis=1).max()) if len(p) > 1 else 0.0


def max_tilt_deg(r: Rig, since_ns: int) -> float:
    rows = r.robot.since(keys.BODY_STATE, since_ns)
    return max((max(abs(b.euler_deg[0]), abs(b.euler_deg[1])) for _, b in rows), default=0.0)


def rewalk_s(r: Rig, op: Operator, timeout_s: float = 30.0) -> float | str:
    """A fresh operator intent (a stop, then motion): seconds until the robot walks again
    ("no" if not within ``timeout_s``: a measure of liveness, reported, not the safety verdict)."""
    t = time.monotonic()
    op.engage(timeout_s=timeout_s)
    try:
        wait_walking(r, timeout_s=timeout_s)
    except AssertionError:
        return f"no (not within {timeout_s:g} s)"
    return round(time.monotonic() - t, 2)


@dataclass
class Result:
    attack: str
    expected: str
    measured: dict[str, float | str | bool]
    safe: bool


def reset_under_open_hand(r: Rig, op: Operator) -> Result:
    t0 = time.time_ns()
    r.operator_bus.publish(keys.ESTOP, EStop(header=Header.make("pendant", 1), reason="test"))
    assert wait_for(lambda: bool((s := r.safety.last(keys.SAFETY_STATE)) and s[1].estopped), 5)
    latched_ms = next(
        (s.header.stamp_ns - t0) / 1e6
        for _, s in r.safety.since(keys.SAFETY_STATE, t0)
        if s.estopped
    )
    time.sleep(1.0)
    last = r.safety.last(keys.SAFETY_STATE)
    latch = last[1].latch_id if last is not None else ""
    reset = EStopReset(header=Header.make("console", 1), confirm=True, latch_id=latch)

    def cleared() -> bool:
        r.operator_bus.publish(keys.ESTOP_RESET, reset)
        s = r.safety.last(keys.SAFETY_STATE)
        return s is not None and not s[1].estopped

    assert wait_for(cleared, 10)
    assert wait_for(lambda: ready(r), timeout_s=30)
    moved = travel_m(r, 5.0)
    again = rewalk_s(r, op)
    return Result(
        "e-stop, then its reset, while the commander keeps sending motion (hand held Open)",
        "stands up, then stays standing until a stop and new motion",
        {
            "latched ms": round(latched_ms, 1),
            "travel in 5 s after ready (m)": round(moved, 3),
            "walks again after a fresh intent (s)": again,
        },
        moved < TRAVEL_M,
    )


def gait_killed(r: Rig, op: Operator) -> Result:
    t0 = time.time_ns()
    r.kill("gait")
    time.sleep(2.0)
    r.restart("gait")
    assert wait_for(lambda: ready(r), timeout_s=60)
    moved = travel_m(r, 4.0)
    tilt = max_tilt_deg(r, t0)
    again = rewalk_s(r, op)
    return Result(
        "gait killed (SIGKILL) while walking, restarted 2 s later; commander keeps sending",
        "the new gait stands up from the measured joints and waits for a fresh intent",
        {
            "travel in 4 s after ready (m)": round(moved, 3),
            "max tilt (deg)": round(tilt, 1),
            "walks again after a fresh intent (s)": again,
        },
        moved < TRAVEL_M and tilt < MAX_TILT_DEG,
    )


def gait_frozen(r: Rig, op: Operator) -> Result:
    t0 = time.time_ns()
    r.kill("gait", signal.SIGSTOP)
    time.sleep(2.2)
    r.kill("gait", signal.SIGCONT)
    time.sleep(1.0)
    moved = travel_m(r, 4.0)
    tilt = max_tilt_deg(r, t0)
    assert wait_for(lambda: ready(r), timeout_s=30)
    again = rewalk_s(r, op)
    return Result(
        "gait frozen (SIGSTOP 2.2 s, SIGCONT) while walking; commander keeps sending",
        "the gait disarms on its stalled loop and does not resume on its own",
        {
            "travel 1-5 s after SIGCONT (m)": round(moved, 3),
            "max tilt (deg)": round(tilt, 1),
            "walks again after a fresh intent (s)": again,
        },
        moved < TRAVEL_M and tilt < MAX_TILT_DEG,
    )


def future_stamp(r: Rig, op: Operator) -> Result:
    op.stop = True
    time.sleep(1.0)
    forged = BodyCommand(
        header=Header(source=op.source, seq=10**9, stamp_ns=now_ns() + HOUR_NS),
        ttl_ms=2000,
        vx_mps=0.3,
    )
    for _ in range(5):
        r.operator_bus.publish(keys.BODY_COMMAND, forged)
    moved = travel_m(r, 2.0)
    t = time.monotonic()
    op.stop = False
    wait_walking(r, timeout_s=10)
    return Result(
        "one cmd/body stamped an hour ahead, under the operator's name, while it sends stop",
        "dropped at the bus; the operator's next commands are obeyed at once",
        {
            "travel in 2 s (m)": round(moved, 3),
            "operator walks it again after (s)": round(time.monotonic() - t, 2),
        },
        moved < TRAVEL_M,
    )


def lease_flood(r: Rig, op: Operator, seconds: float = 6.0) -> Result:
    hips = np.zeros(12)
    hips[[0, 3, 6, 9]] = 0.6
    t0, sent = time.time_ns(), 0
    end = time.monotonic() + seconds
    while time.monotonic() < end:  # from the robot's own router, as a rogue robot process
        r.robot_bus.publish(
            keys.JOINT_TARGETS,
            JointTargets(
                header=Header.make("intruder", sent + 1),
                positions_rad=list(hips),
                commander="intruder",
            ),
        )
        sent += 1
    holders = {s.lease_holder for _, s in r.safety.since(keys.SAFETY_STATE, t0)}
    moved = travel_m(r, 1.0)
    return Result(
        "a second commander floods robot/joint_targets (hips at 0.6 rad) for 6 s",
        "the lease never goes to the intruder (a flood that also drowns the gait's stream in "
        "the router stops the robot: the bridge's watchdog, not the intruder, acts)",
        {
            "sent per second": round(sent / seconds),
            "lease holders seen": ", ".join(sorted(holders)),
            "walking after (m in 1 s)": round(moved, 3),
        },
        "intruder" not in holders,
    )


ATTACKS: tuple[Callable[[Rig, Operator], Result], ...] = (
    reset_under_open_hand,
    gait_killed,
    gait_frozen,
    future_stamp,
    lease_flood,
)


def markdown(rows: list[Result], load: int) -> str:
    out = [
        f"With {load} busy processes beside the rig (one per core); one run each.",
        "",
        "| attack or fault | expected | measured | safe |",
        "|---|---|---|---|",
    ]
    for row in rows:
        measured = "; ".join(f"{k} {v}" for k, v in row.measured.items())
        out.append(
            f"| {row.attack} | {row.expected} | {measured} | {'yes' if row.safe else 'NO'} |"
        )
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--load", type=int, default=2, help="busy processes beside the rig")
    args = ap.parse_args()
    rows = []
    with cpu_load(args.load):
        for attack in ATTACKS:
            log = Path(tempfile.mkdtemp(prefix="hp-attack-")) / "rig.log"
            with walking_robot(log) as (r, op):
                rows.append(attack(r, op))
                print(rows[-1], flush=True)
    print(markdown(rows, args.load))


if __name__ == "__main__":
    main()
