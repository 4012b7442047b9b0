"""The safety chain between joint targets and the servos: pure logic, time passed in by the caller.

Every target goes through, in order: reject (NaN/inf, wrong joint set, stale or replayed,
derived from a synthetic camera when the servos are real), lease (one commander at a time,
taken over only once its holder is silent), clamp to joint limits; every output through the
start-up ramp or the rate limit. The watchdog holds, then sits and releases torque when targets
stop; the e-stop latches torque off until a confirmed reset that names that latch. Torque comes
on only after the goal register took the ramp's first pose; any driver failure on the way
turns it off again, and failures on consecutive ticks latch the e-stop.
"""

from __future__ import annotations

import secrets
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from hyperpalm_schemas import JOINT_NAMES, InputSource, JointTargets, SafetyLayer

_TRANSIENT = (SafetyLayer.REJECT, SafetyLayer.LEASE, SafetyLayer.CLAMP, SafetyLayer.RATE_LIMIT)
_MAX_DT_S = 0.05
"""A late tick may not buy a bigger step than this much time at full speed."""


class Phase(StrEnum):
    OFF = "off"
    """Torque off: at start-up, after sitting down, or after an e-stop reset."""
    RAMP = "ramp"
    ACTIVE = "active"
    HOLD = "hold"
    SIT = "sit"
    ESTOP = "estop"


_PHASE_LAYER = {
    Phase.OFF: SafetyLayer.TORQUE_OFF,
    Phase.RAMP: SafetyLayer.STARTUP_RAMP,
    Phase.ACTIVE: SafetyLayer.NONE,
    Phase.HOLD: SafetyLayer.WATCHDOG_HOLD,
    Phase.SIT: SafetyLayer.WATCHDOG_SIT,
    Phase.ESTOP: SafetyLayer.ESTOP,
}


@dataclass(frozen=True)
class SafetyConfig:
    """Limits and timings; times in seconds, speeds in rad/s."""

    lower: np.ndarray
    upper: np.ndarray
    sit_pose: np.ndarray
    max_speed_rps: float = 4.0
    hold_after_s: float = 0.1
    sit_after_s: float = 1.0
    sit_speed_rps: float = 0.5
    sit_settle_s: float = 0.3
    ramp_s: float = 2.0
    lease_s: float = 0.5
    max_age_s: float = 0.5
    """Targets stamped further than this from now (either way) are refused; 0 disables."""
    hold_pose: np.ndarray | None = None
    """None: the watchdog holds the last command. Else it settles there at hold_settle_rps
    (the stance, so a trot frozen on two legs puts its swing feet down before it tips)."""
    hold_settle_rps: float = 3.0
    startup_margin_rad: float = 0.35
    """Refuse torque if the measured pose is further than this outside the limits."""
    sticky_s: float = 0.5
    """How long a one-off layer (reject, lease, clamp, rate limit) stays the reported one."""
    max_driver_faults: int = 10
    """Consecutive ticks with a failed driver call that latch the e-stop."""
    refuse_synthetic: bool = False
    """Refuse targets derived from a demo or playback camera (or of unknown source): set for
    real servos, so a scripted hand can never drive hardware by accident."""

    def __post_init__(self) -> None:
        for name in ("lower", "upper", "sit_pose"):
            v = np.asarray(getattr(self, name), dtype=np.float64)
            if v.shape != (len(JOINT_NAMES),) or not np.all(np.isfinite(v)):
                raise ValueError(f"{name} must be 12 finite values")
        if self.hold_pose is not None and (
            np.shape(self.hold_pose) != (len(JOINT_NAMES),)
            or not np.all(np.isfinite(self.hold_pose))
        ):
            raise ValueError("hold_pose must be 12 finite values")
        if not np.all(self.lower < self.upper):
            raise ValueError("lower limits must be below upper limits")
        if not 0 < self.hold_after_s < self.sit_after_s:
            raise ValueError("need 0 < hold_after_s < sit_after_s")
        if (
            min(
                self.max_speed_rps,
                self.sit_speed_rps,
                self.hold_settle_rps,
                self.ramp_s,
                self.lease_s,
            )
            <= 0
        ):
            raise ValueError("speeds, ramp and lease times must be positive")


@dataclass(frozen=True)
class Command:
    """What to send to the driver this tick: positions only while torque is on.

    ``enable``: torque is off at the driver and must come on this tick: write ``positions`` to
    the goal register first, then enable torque, and report both with ``torque_result``.
    """

    torque: bool
    positions: np.ndarray | None
    enable: bool = False


@dataclass
class Counters:
    rejected: int = 0
    clamped: int = 0
    lease_refused: int = 0
    rate_limited: int = 0
    resets_refused: int = 0
    torque_on_failed: int = 0


@dataclass
class _Notes:
    last: dict[SafetyLayer, float] = field(default_factory=dict)
    reason: dict[SafetyLayer, str] = field(default_factory=dict)

    def note(self, layer: SafetyLayer, now: float, reason: str) -> None:
        self.last[layer] = now
        self.reason[layer] = reason


class SafetyChain:
    """Turns offered targets and the measured pose into one safe command per tick."""

    def __init__(self, config: SafetyConfig) -> None:
        self.cfg = config
        self.phase = Phase.OFF
        self.counters = Counters()
        self.lease_holder = ""
        self._lease_seen = -1e18
        self._last_seq = -1
        self._target: np.ndarray | None = None
        self._target_time = -1e18
        self._measured: np.ndarray | None = None
        self._cmd: np.ndarray | None = None
        self._last_step: float | None = None
        self._ramp_from = np.zeros(len(JOINT_NAMES))
        self._ramp_t0 = 0.0
        self._sit_from = np.zeros(len(JOINT_NAMES))
        self._sit_t0 = 0.0
        self._sit_s = 0.0
        self._notes = _Notes()
        self._phase_reason = "waiting for a commander"
        self._handover = False
        """A new commander took the lease: its targets start with a ramp, not a jump."""
        self._held_ramp = False
        """The watchdog hold interrupted a ramp: when targets resume, the ramp starts again
        from the held pose (resuming straight into the targets would cover the rest of a
        stand-up at the full rate limit)."""
        self.latch_id = ""
        """The latched e-stop's id ('' while none is latched): a reset must name it."""
        self._driver_torque = False
        """Whether the driver confirmed torque on (goal written, torque enabled)."""
        self.driver_faults = 0
        """Consecutive ticks in which a driver call failed."""
        self.commander_armed = True
        """Whether the lease holder's last targets said it obeys motion (reported, not acted on:
        the operator side stops and re-engages when it is false)."""

    # --- inputs ------------------------------------------------------------------------
    def estop(self, now: float, reason: str = "") -> None:
        """Latch the e-stop: torque off now, every target ignored until ``reset``."""
        if self.phase != Phase.ESTOP:
            self._set_phase(Phase.ESTOP, f"e-stop: {reason or 'no reason given'}")
            # Random, not a counter: a restarted bridge must not reuse an id a recorded reset
            # names.
            self.latch_id = secrets.token_hex(8)
        self._drop_lease()

    def reset(self, now: float, confirm: object, latch_id: str, reason: str = "") -> bool:
        """Clear the latched e-stop named ``latch_id``, only with ``confirm`` exactly True.
        Torque stays off until new targets arrive, and they start with the ramp."""
        if self.phase != Phase.ESTOP:
            return False
        problem = ""
        if confirm is not True:
            problem = "confirm is not true"
        elif latch_id != self.latch_id:
            problem = f"it names latch {latch_id[:16]!r}, the latched e-stop is {self.latch_id!r}"
        if problem:
            self.counters.resets_refused += 1
            self._notes.note(SafetyLayer.ESTOP, now, f"reset refused: {problem}")
            return False
        self._set_phase(Phase.OFF, f"e-stop reset: {reason or 'no reason given'}")
        self.latch_id = ""
        self._target, self._target_time = None, -1e18
        return True

    def driver_tick(self, now: float, failed: str) -> bool:
        """Count this tick's driver failure (``failed`` says which call, '' for none); True if
        the failures on consecutive ticks just latched the e-stop."""
        self.driver_faults = self.driver_faults + 1 if failed else 0
        if self.driver_faults < self.cfg.max_driver_faults or self.estopped:
            return False
        self.estop(now, f"driver failed {self.driver_faults} ticks in a row ({failed})"[:190])
        return True

    def torque_result(self, now: float, ok: bool, problem: str = "") -> None:
        """The driver's answer to a Command with ``enable``: both calls done, or not. A failure
        leaves torque off (the caller turns it off) and the next fresh target starts over."""
        if ok:
            self._driver_torque = True
            return
        self.counters.torque_on_failed += 1
        self._driver_torque = False
        self._set_phase(Phase.OFF, f"torque-on failed, torque off: {problem}"[:190])

    def offer_latest(self, now: float, latest: dict[str, JointTargets]) -> JointTargets | None:
        """Offer each commander's newest targets, the lease holder's first, so that no other
        sender can take the lease while the holder speaks; the accepted message, if any."""
        accepted = None
        holder = latest.get(self.lease_holder)
        ordered = ([holder] if holder is not None else []) + [
            m for c, m in latest.items() if c != self.lease_holder
        ]
        for msg in ordered:
            if self.offer(now, msg):
                accepted = msg
        return accepted

    def offer(self, now: float, msg: JointTargets) -> bool:
        """Check one JointTargets message; True if it became the current target."""
        if self.phase == Phase.ESTOP:
            return False
        try:
            q = np.asarray(msg.positions_rad, dtype=np.float64)
        except (TypeError, ValueError):
            q = np.full(1, np.nan)  # not numbers at all: refused below like NaN
        problem = self._invalid(now, msg, q)
        if problem:
            self.counters.rejected += 1
            self._notes.note(SafetyLayer.REJECT, now, f"{msg.commander}: {problem}")
            return False
        if not self._lease_ok(now, msg.commander):
            self.counters.lease_refused += 1
            self._notes.note(
                SafetyLayer.LEASE,
                now,
                f"{msg.commander} refused: {self.lease_holder} holds the lease",
            )
            return False
        if msg.commander == self.lease_holder and msg.header.seq <= self._last_seq:
            self.counters.rejected += 1
            self._notes.note(SafetyLayer.REJECT, now, f"{msg.commander}: old seq {msg.header.seq}")
            return False
        clamped = np.minimum(np.maximum(q, self.cfg.lower), self.cfg.upper)  # np.clip, cheaper
        if (clamped != q).any():
            self.counters.clamped += 1
            joints = [JOINT_NAMES[i] for i in np.flatnonzero(clamped != q)]
            self._notes.note(SafetyLayer.CLAMP, now, f"clamped {', '.join(joints)}")
        if msg.commander != self.lease_holder:
            self._handover = True
        self.lease_holder, self._lease_seen, self._last_seq = msg.commander, now, msg.header.seq
        self._target, self._target_time = clamped, now
        self.commander_armed = msg.armed
        return True

    def _invalid(self, now: float, msg: JointTargets, q: np.ndarray) -> str:
        if tuple(msg.names) != JOINT_NAMES:
            return "wrong joint set"
        if q.shape != (len(JOINT_NAMES),):
            return f"{q.size} positions, need {len(JOINT_NAMES)}"
        if not np.isfinite(q).all():
            return "non-finite position"
        age = now - msg.header.stamp_ns / 1e9
        if self.cfg.max_age_s > 0 and abs(age) > self.cfg.max_age_s:
            return f"stamp {age * 1e3:.0f} ms from now"
        if self.cfg.refuse_synthetic and msg.input_source in (
            InputSource.SYNTHETIC,
            InputSource.UNKNOWN,
        ):
            return f"derived from a {msg.input_source} camera source: real servos refuse it"
        return ""

    def _lease_ok(self, now: float, commander: str) -> bool:
        if not self.lease_holder or commander == self.lease_holder:
            return True
        if now - self._lease_seen > self.cfg.lease_s:
            self._notes.note(SafetyLayer.LEASE, now, f"lease of {self.lease_holder} expired")
            self._drop_lease()
            return True
        return False

    def _drop_lease(self) -> None:
        self.lease_holder, self._lease_seen, self._last_seq = "", -1e18, -1

    # --- output ------------------------------------------------------------------------
    def step(self, now: float, measured: np.ndarray | None) -> Command:
        """Advance the chain to ``now``; ``measured`` is the driver's read-back, if any."""
        if measured is not None and measured.shape == (12,) and np.isfinite(measured).all():
            self._measured = np.array(measured, dtype=np.float64)
        dt = 0.0 if self._last_step is None else min(max(now - self._last_step, 0.0), _MAX_DT_S)
        self._last_step = now
        if now - self._lease_seen > self.cfg.lease_s and self.lease_holder:
            self._notes.note(SafetyLayer.LEASE, now, f"lease of {self.lease_holder} expired")
            self._drop_lease()
        if self.phase == Phase.ESTOP or (self.phase == Phase.OFF and not self._fresh(now)):
            return self._torque_off()
        if self.phase == Phase.OFF:
            start = self._measured if self._measured is not None else self._cmd
            if start is not None and not self._plausible(start):
                self._phase_reason = "measured pose far outside the joint limits: check calibration"
                return self._torque_off()
            self._start_ramp(now, start)
        else:
            resumed = self.phase == Phase.SIT and self._fresh(now)
            handover = self._handover and self.phase in (Phase.RAMP, Phase.ACTIVE, Phase.HOLD)
            if resumed or handover:
                self._start_ramp(now, self._cmd)
        self._handover = False
        self._watchdog(now)
        cmd = self._advance(now, dt)
        if not cmd.torque:
            return self._torque_off()
        return Command(True, cmd.positions, enable=not self._driver_torque)

    def _torque_off(self) -> Command:
        self._driver_torque = False
        return Command(False, None)

    def _fresh(self, now: float) -> bool:
        return self._target is not None and now - self._target_time <= self.cfg.hold_after_s

    def _plausible(self, q: np.ndarray) -> bool:
        m = self.cfg.startup_margin_rad
        return bool(np.all(q >= self.cfg.lower - m) and np.all(q <= self.cfg.upper + m))

    def _start_ramp(self, now: float, start: np.ndarray | None) -> None:
        # With no read-back (hobby servos) the best guess is that the robot rests sitting.
        self._ramp_from = self.cfg.sit_pose.copy() if start is None else start.copy()
        self._cmd = self._ramp_from.copy()
        self._ramp_t0 = now
        self._set_phase(
            Phase.RAMP, f"ramping to {self.lease_holder}'s targets over {self.cfg.ramp_s:g} s"
        )

    def _watchdog(self, now: float) -> None:
        if self.phase not in (Phase.RAMP, Phase.ACTIVE, Phase.HOLD):
            return
        age = now - self._target_time
        if age > self.cfg.sit_after_s:
            assert self._cmd is not None
            self._sit_from, self._sit_t0 = self._cmd.copy(), now
            self._sit_s = (
                float(np.max(np.abs(self.cfg.sit_pose - self._cmd))) / self.cfg.sit_speed_rps
            )
            self._set_phase(Phase.SIT, f"no targets for {age * 1e3:.0f} ms: sitting down")
        elif age > self.cfg.hold_after_s and self.phase != Phase.HOLD:
            self._held_ramp = self.phase == Phase.RAMP
            self._set_phase(Phase.HOLD, f"no targets for {age * 1e3:.0f} ms: holding")
        elif age <= self.cfg.hold_after_s and self.phase == Phase.HOLD:
            if self._held_ramp:
                self._start_ramp(now, self._cmd)
            else:
                self._set_phase(Phase.ACTIVE, "targets resumed")
            self._held_ramp = False

    def _advance(self, now: float, dt: float) -> Command:
        assert self._cmd is not None
        if self.phase == Phase.HOLD:
            if self.cfg.hold_pose is not None:
                lim = min(self.cfg.hold_settle_rps, self.cfg.max_speed_rps) * dt
                self._cmd = self._cmd + np.clip(self.cfg.hold_pose - self._cmd, -lim, lim)
            return Command(True, self._cmd.copy())
        if self.phase == Phase.SIT:
            s = 1.0 if self._sit_s <= 0 else min(1.0, (now - self._sit_t0) / self._sit_s)
            self._cmd = self._sit_from + s * (self.cfg.sit_pose - self._sit_from)
            if s >= 1.0 and now - self._sit_t0 - self._sit_s >= self.cfg.sit_settle_s:
                self._set_phase(Phase.OFF, "sat down after the watchdog: torque off")
                return Command(False, None)
            return Command(True, self._cmd.copy())
        assert self._target is not None
        desired = self._target
        if self.phase == Phase.RAMP:
            alpha = min(1.0, (now - self._ramp_t0) / self.cfg.ramp_s)
            desired = self._ramp_from + alpha * (self._target - self._ramp_from)
            if alpha >= 1.0:
                self._set_phase(Phase.ACTIVE, f"following {self.lease_holder}")
        wanted = desired - self._cmd
        limit = self.cfg.max_speed_rps * dt
        step = np.minimum(np.maximum(wanted, -limit), limit)
        if (step != wanted).any():
            self.counters.rate_limited += 1
            self._notes.note(
                SafetyLayer.RATE_LIMIT, now, f"rate limited to {self.cfg.max_speed_rps:g} rad/s"
            )
        self._cmd = self._cmd + step
        if not np.isfinite(self._cmd).all():  # cannot happen; if it does, fail safe
            self.estop(now, "internal error: non-finite command")
            return Command(False, None)
        return Command(True, self._cmd.copy())

    def _set_phase(self, phase: Phase, reason: str) -> None:
        self.phase = phase
        self._phase_reason = reason

    # --- reporting ---------------------------------------------------------------------
    @property
    def last_step_s(self) -> float:
        return self._last_step or 0.0

    @property
    def estopped(self) -> bool:
        return self.phase == Phase.ESTOP

    @property
    def torque(self) -> bool:
        return self.phase not in (Phase.OFF, Phase.ESTOP)

    def layer(self, now: float) -> tuple[SafetyLayer, str]:
        """The layer that acted (most severe first) and why."""
        layer = _PHASE_LAYER[self.phase]
        if layer != SafetyLayer.NONE:
            return layer, self._phase_reason
        for t in _TRANSIENT:
            if now - self._notes.last.get(t, -1e18) <= self.cfg.sticky_s:
                return t, self._notes.reason[t]
        return SafetyLayer.NONE, self._phase_reason
