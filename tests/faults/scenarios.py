"""Fault scenarios on a running Rig: inject, time the safe state, undo, time the recovery.

Each returns a Row. Times are wall-clock ms from the moment the fault was injected (or, for
recovery, undone), measured on the robot side's router from message receive times and stamps.
"""

from __future__ import annotations

import signal
import time
from dataclasses import dataclass, field

import numpy as np
from rig import Commander, Rig

from hyperpalm_runtime.testing import wait_for
from hyperpalm_schemas import SafetyLayer, keys

MOVING_LAYERS = (SafetyLayer.NONE, SafetyLayer.RATE_LIMIT, SafetyLayer.CLAMP)
STILL_RAD = 3e-3
"""A joint-target step (per 10 ms tick) past which the legs count as stepping: a trot moves
the joints at over 1 rad/s, the balance feedback's corrections on a standing robot far less."""
"""A joint target change per 10 ms tick below this on every joint: the gait is not stepping."""


@dataclass
class Row:
    fault: str
    expected: str
    safe: str
    """What counts as safe for this fault (docs/faults.md)."""
    safe_ms: float | None
    recovery_ms: float | None
    notes: dict[str, float | str | bool | None] = field(default_factory=dict)

    def cells(self) -> list[str]:
        def ms(v: float | None) -> str:
            return "—" if v is None else f"{v:.0f} ms"

        def note(v: float | str | bool | None) -> str:
            return f"{v:.0f} ms" if isinstance(v, float) else "not reached" if v is None else str(v)

        notes = ", ".join(f"{k} {note(v)}" for k, v in self.notes.items())
        return [self.fault, self.expected, ms(self.safe_ms), ms(self.recovery_ms), notes]


# --- measurements --------------------------------------------------------------------------


def layer_after(r: Rig, t0: int, layers: tuple[SafetyLayer, ...]) -> float | None:
    """ms from t0 to the stamp of the first SafetyState on one of ``layers``."""
    for _, s in r.safety.since(keys.SAFETY_STATE, t0):
        if s.layer in layers and s.header.stamp_ns >= t0:
            return (s.header.stamp_ns - t0) / 1e6
    return None


def bridge_following(r: Rig) -> bool:
    last = r.safety.last(keys.SAFETY_STATE)
    return last is not None and last[1].torque_enabled and last[1].layer in MOVING_LAYERS


def stepping_at(r: Rig, t_from: int) -> bool:
    rows = r.robot.since(keys.JOINT_TARGETS, t_from)
    if len(rows) < 3:
        return False
    q = np.array([m.positions_rad for _, m in rows])
    return bool(np.abs(np.diff(q, axis=0)).max() > STILL_RAD)


def still_after(r: Rig, t0: int, t_end: int) -> float | None:
    """ms from t0 to the last joint-target step before t_end (None: never still, or no data)."""
    rows = [(t, m) for t, m in r.robot.since(keys.JOINT_TARGETS, t0 - int(50e6)) if t <= t_end]
    if len(rows) < 10:
        return None
    q = np.array([m.positions_rad for _, m in rows])
    moving = np.flatnonzero(np.abs(np.diff(q, axis=0)).max(axis=1) > STILL_RAD)
    if not len(moving):
        return 0.0
    last = int(moving[-1]) + 1
    if rows[last][0] > t_end - int(300e6):  # still moving at the end of the window
        return None
    return max(0.0, (rows[last][0] - t0) / 1e6)


def zero_velocity_at_gait(r: Rig, t0: int) -> float | None:
    """ms from t0 until the gait's command is zero: a stop received, or the last command's TTL."""
    cmds = r.robot.since(keys.BODY_COMMAND, t0 - int(3e9))
    before = [(t, c) for t, c in cmds if t < t0]
    after = [(t, c) for t, c in cmds if t >= t0]
    for t, c in after:
        if c.stop:  # a zero-velocity command that is not a stop still moves the body pose
            return (t - t0) / 1e6
    live = after[-1] if after else (before[-1] if before else None)
    if live is None:
        return None
    return max(0.0, (live[0] + live[1].ttl_ms * 1e6 - t0) / 1e6)


def walking(r: Rig, since: int) -> bool:
    return bridge_following(r) and stepping_at(r, max(since, time.time_ns() - int(0.3e9)))


def wait_walking(r: Rig, timeout_s: float = 60.0) -> None:
    t = time.time_ns()
    assert wait_for(lambda: walking(r, t), timeout_s=timeout_s), (
        f"robot not walking; last safety {r.safety.last(keys.SAFETY_STATE)}; dead {r.dead()}"
    )


def recovery_ms(r: Rig, t1: int, timeout_s: float = 45.0) -> float | None:
    ok = wait_for(lambda: walking(r, t1), timeout_s=timeout_s)
    return (time.time_ns() - t1) / 1e6 if ok else None


# --- robot rig: scripted commander, gait, bridge in the sim --------------------------------

BRIDGE = "bridge holds (watchdog 100 ms), sits (1 s), torque off"
GAIT = "gait command expires (TTL 200 ms), gait stands"


def bridge_fault(r: Rig, fault: str, inject, undo, down_s: float = 2.2, rec_s: float = 45.0) -> Row:  # type: ignore[no-untyped-def]
    wait_walking(r)
    t0 = inject()
    time.sleep(down_s)
    hold = layer_after(r, t0, (SafetyLayer.WATCHDOG_HOLD,))
    sit = layer_after(r, t0, (SafetyLayer.WATCHDOG_SIT,))
    off = layer_after(r, t0, (SafetyLayer.TORQUE_OFF,))
    t1 = time.time_ns()
    undo()
    rec = recovery_ms(r, t1, rec_s)
    return Row(
        fault,
        BRIDGE,
        "bridge watchdog_hold",
        hold,
        rec,
        {"sit": sit, "torque off": off, "down": f"{down_s:.1f} s"},
    )


def kill_service(r: Rig, name: str, down_s: float = 2.2) -> Row:
    return bridge_fault(
        r,
        f"kill {name} (SIGKILL), restart",
        lambda: r.kill(name),
        lambda: r.restart(name),
        down_s=down_s,
    )


def freeze_service(r: Rig, name: str) -> Row:
    return bridge_fault(
        r,
        f"freeze {name} (SIGSTOP 2.2 s, SIGCONT)",
        lambda: r.kill(name, signal.SIGSTOP),
        lambda: r.kill(name, signal.SIGCONT),
    )


def restart_robot_router(r: Rig, down_s: float = 1.5) -> Row:
    row = bridge_fault(
        r,
        f"robot router killed, restarted after {down_s} s",
        lambda: r.kill("router_robot"),
        lambda: r.restart("router_robot"),
        down_s=down_s,
        # Recovery (re-dial, then the commander's fresh intent and the 2 s ramp) took 6.7-11.8 s
        # under load; the robot is safe (seated) meanwhile, so this only bounds the test.
        rec_s=120.0,
    )
    return row


def kill_bridge(r: Rig) -> Row:
    """The bridge is the safety chain: nothing on the bus can make the robot safer without it."""
    wait_walking(r)
    r.kill("servo_bridge")
    time.sleep(1.0)
    alive = r.proc("gait").poll() is None
    t1 = time.time_ns()
    r.restart("servo_bridge")
    assert wait_for(lambda: bool(r.safety.since(keys.SAFETY_STATE, t1)), timeout_s=60)
    first = r.safety.since(keys.SAFETY_STATE, t1)[0][1]
    up = (first.header.stamp_ns - t1) / 1e6
    rec = recovery_ms(r, t1)
    return Row(
        "kill servo_bridge (SIGKILL), restart",
        "none in software (servos keep their last goal); the restarted bridge comes up "
        "torque-off and ramps from the measured pose",
        "restarted bridge starts torque-off or ramping",
        None,
        rec,
        {"restarted bridge's first state": str(first.layer), "after": up, "gait alive": alive},
    )


def link_fault(r: Rig, c: Commander, fault: str, inject, undo, down_s: float = 2.0) -> Row:  # type: ignore[no-untyped-def]
    wait_walking(r)
    t0 = time.time_ns()
    inject()
    time.sleep(down_s)
    zero = zero_velocity_at_gait(r, t0)
    still = still_after(r, t0, time.time_ns())
    bridge = layer_after(r, t0, (SafetyLayer.WATCHDOG_HOLD, SafetyLayer.TORQUE_OFF))
    t1 = time.time_ns()
    undo()
    rec = recovery_ms(r, t1)
    return Row(
        fault,
        GAIT,
        "zero velocity at the gait",
        zero,
        rec,
        {"gait steps until": still, "bridge watchdog": "none" if bridge is None else bridge},
    )


def slow_link(r: Rig, c: Commander, delay_s: float = 0.3) -> Row:
    """A slow link delays everything, the operator's stop too; the robot keeps walking."""
    wait_walking(r)
    r.proxy.delay_s = delay_s
    time.sleep(2.0)
    kept = walking(r, time.time_ns() - int(0.3e9))
    t0 = time.time_ns()
    c.stop_cmd = True
    assert wait_for(
        lambda: (
            zero_velocity_at_gait(r, t0) is not None
            and any(m.stop for _, m in r.robot.since(keys.BODY_COMMAND, t0))
        ),
        timeout_s=5,
    )
    zero = zero_velocity_at_gait(r, t0)
    time.sleep(1.5)
    still = still_after(r, t0, time.time_ns())
    t1 = time.time_ns()
    c.stop_cmd = False
    r.proxy.delay_s = 0.0
    rec = recovery_ms(r, t1)
    return Row(
        f"slow link (+{delay_s * 1e3:.0f} ms each way), operator sends stop",
        "keeps walking; the stop arrives one link delay late",
        "stop at the gait",
        zero,
        rec,
        {"walking while slow": kept, "gait steps until": still},
    )


# --- pipeline rig: demo camera -> ... -> gait -> bridge (sim) --------------------------------


def operator_active(r: Rig, for_s: float = 0.4) -> bool:
    """Modes has been driving (no stop) for ``for_s``, and its last command is fresh."""
    now = time.time_ns()
    rows = [m for _, m in r.robot.since(keys.BODY_COMMAND, now - int(for_s * 1e9))]
    rows = [m for m in rows if m.header.source == "modes"]
    last = r.robot.last(keys.BODY_COMMAND)
    return (
        len(rows) >= max(3, int(for_s * 25))  # modes sends at 50 Hz
        and not any(m.stop for m in rows)
        and last is not None
        and now - last[0] < 100e6
    )


def pipeline_fault(r: Rig, fault: str, expected: str, inject, undo, down_s: float = 2.0) -> Row:  # type: ignore[no-untyped-def]
    assert wait_for(lambda: operator_active(r), timeout_s=90), "modes never drove the robot"
    t0 = inject()
    time.sleep(down_s)
    zero = zero_velocity_at_gait(r, t0)
    still = still_after(r, t0, time.time_ns())
    bridge = layer_after(r, t0, (SafetyLayer.WATCHDOG_HOLD, SafetyLayer.TORQUE_OFF))
    stops = [m for _, m in r.robot.since(keys.BODY_COMMAND, t0) if m.stop]
    t1 = time.time_ns()
    undo()
    ok = wait_for(
        lambda: operator_active(r, 0.1) and time.time_ns() - t1 > 0.2e9,
        timeout_s=90,
    )
    rec = (time.time_ns() - t1) / 1e6 if ok else None
    return Row(
        fault,
        expected,
        "zero velocity at the gait",
        zero,
        rec,
        {
            "via": "modes stop" if stops else "TTL expiry",
            "gait steps until": still,
            "bridge watchdog": "none" if bridge is None else bridge,
        },
    )
