"""The modes service: gestures and hand poses in, mode state and body commands out.

Wiring only: it pairs each frame's gesture and pose, feeds frames, the robot's safety state and
the clock offset to the pure ``Clutch`` (clutch.py, with its interlock), and publishes what the
clutch returns. A thread measures the clock offset with the robot's clock queryable.
"""

from __future__ import annotations

import logging
import threading
import time
from typing import ClassVar

from hyperpalm_modes.clutch import Clutch, Drive, Stop
from hyperpalm_modes.gait_settings import GaitSettingsWatch
from hyperpalm_modes.lookahead import Lookahead, PathJob, PathWorker
from hyperpalm_modes.mapping import Mapper
from hyperpalm_modes.pairing import Pairer
from hyperpalm_modes.settings import ModesSettings
from hyperpalm_modes.state_machine import State
from hyperpalm_robot.prediction import BodyPath
from hyperpalm_runtime.bus import Bus
from hyperpalm_runtime.clock import ClockSample, probe_clock
from hyperpalm_runtime.service import Service, run_service
from hyperpalm_runtime.settings import HyperpalmSettings
from hyperpalm_schemas import (
    BodyCommand,
    CommandPreview,
    HealthStatus,
    InputSource,
    ModePhase,
    ModeState,
    keys,
)
from hyperpalm_schemas.preview import PATH_POINTS

log = logging.getLogger("hyperpalm.modes")

REALTIME_PRIORITY = 10
_AXES = ("vx", "vy", "z", "roll", "pitch", "yaw")
LIVE_SETTINGS = (
    *(f"{a}_{k}" for a in _AXES for k in ("gain", "max", "slew")),
    *(f"{a}_dead_{'m' if a in ('vx', 'vy', 'z') else 'rad'}" for a in _AXES),
    "turn_gain",
    "turn_max",
    "turn_slew",
    "confirm_frames",
    "min_quality",
    "preview",
    "preview_horizon_s",
    "lookahead_s",
    "preview_period_s",
    "preview_still_s",
    "preview_still_m",
    "preview_still_rad",
)
"""What the operator may tune while driving: the mapping (gains, dead zones, limits, slews),
debouncing, the pose quality needed to drive and the command preview. Timeouts and the
interlock need a restart."""
"""SCHED_FIFO priority asked for where permitted (below the gait, 20, and the servo bridge, 12):
a short burst per frame on the path from camera to joints, last before the robot."""


class ModesService(Service):
    """Runs the clutch on paired frames; commands at ``rate_hz`` while active."""

    name = "modes"
    rate_hz = 50.0
    tick_on_input = True  # a new gesture/pose is acted on at once, not at the next 20 ms tick
    live_settings: ClassVar[tuple[str, ...]] = LIVE_SETTINGS

    def __init__(
        self,
        bus: Bus,
        settings: ModesSettings | None = None,
        probe_clock: bool = True,
        preview_thread: bool = True,
        ask_gait: bool = True,
        preview_in_child: bool = True,
    ) -> None:
        """``probe_clock``: measure the clock offset to the robot on a thread (off in unit
        tests, which call ``probe_clock_once``). ``preview_thread``: predict the body path on a
        worker (off in unit tests: the tick predicts, and publishes at once), which runs the
        prediction in a child process (``preview_in_child``, else on its own thread).
        ``ask_gait``: ask the gait for its settings on a thread (off in unit tests, which call
        ``gait.ask_once``); their live changes are followed either way."""
        super().__init__(bus)
        s = self.s = settings or ModesSettings()
        self.settings = s
        self.clutch = Clutch(s)
        self.pairer = Pairer(s.pair_wait_s, keep_s=s.max_age_s + s.pair_wait_s)
        self._gestures = bus.events(keys.GESTURE, maxlen=64)
        self._poses = bus.events(keys.HAND_POSE, maxlen=64)
        # Every state in order: a short interruption (a ramp) must not hide behind a later one.
        self._robot = bus.events(keys.SAFETY_STATE, maxlen=64, wake=False)
        self._confirms = bus.events(keys.PREVIEW_CONFIRM, maxlen=8)
        self.lookahead = Lookahead()
        self.gait = GaitSettingsWatch(bus)
        self._next_preview_ns = 0
        self._was_holding = False
        self._worker = (
            PathWorker(self._publish_preview, in_child=preview_in_child) if preview_thread else None
        )
        self._camera = bus.latest(keys.CAMERA_INFO, wake=False)
        self._input_source = InputSource.UNKNOWN
        self._clock_lock = threading.Lock()
        self._clock: ClockSample | None = None
        self._blocked = ""
        self._last_input_ns: int | None = None
        self._last_tick_ns: int | None = None
        self._next_hold_ns = 0
        self._next_state_ns = 0
        self._state_msg = self._mode_state()
        # Replies come from a Zenoh thread: hand it the last published message, never build one.
        bus.declare_queryable(keys.modes_query_key(bus.robot), lambda: self._state_msg)
        self._stop = threading.Event()
        if probe_clock:
            threading.Thread(target=self._probe_clock_loop, name="clock-probe", daemon=True).start()
        if ask_gait:
            threading.Thread(target=self._ask_gait_loop, name="gait-params", daemon=True).start()

    @property
    def state(self) -> State:
        return self.clutch.state

    # --- the clock offset to the robot (a thread: a query blocks) ------------------------
    def probe_clock_once(self, timeout_s: float = 0.5) -> ClockSample | None:
        """Ask the robot for its clock; the offset is its stamp minus our midpoint."""
        sample = probe_clock(self.bus, timeout_s)
        if sample is None:
            return None
        with self._clock_lock:
            self._clock = sample
        return sample

    def _probe_clock_loop(self) -> None:
        while not self._stop.wait(self.s.clock_period_s):
            try:
                self.probe_clock_once()
            except Exception as exc:  # the bus closing at shutdown, or a transient error
                log.debug("clock probe failed: %s", exc)
                time.sleep(self.s.clock_period_s)

    def _ask_gait_loop(self) -> None:
        """At once, then every ``gait_params_period_s`` (every second until it answers)."""
        wait = 0.0
        while not self._stop.wait(wait):
            try:
                heard = self.gait.ask_once()
            except Exception as exc:  # the bus closing at shutdown, or a transient error
                log.debug("asking the gait for its settings failed: %s", exc)
                heard = False
            wait = self.s.gait_params_period_s if heard else min(1.0, self.s.gait_params_period_s)

    def close(self) -> None:
        self._stop.set()
        if self._worker is not None:
            self._worker.close()

    def child_pids(self) -> list[int]:
        pid = self._worker.child_pid if self._worker is not None else None
        return [pid] if pid is not None else []

    def apply_settings(self, new: HyperpalmSettings) -> None:
        """The mapping and debouncing take the new settings at once; a drive in progress goes
        on from where it is, slewing to the new target."""
        assert isinstance(new, ModesSettings)
        self.settings = self.s = new
        self.clutch.s = new
        self.clutch.mapper = Mapper(new)
        self.clutch.debounce.confirm_frames = new.confirm_frames
        self.clutch.gate.s = new

    # --- the loop --------------------------------------------------------------------
    def tick(self, now_ns: int) -> None:
        last = self._last_tick_ns
        dt = min(0.1, max(0.0, (now_ns - last) / 1e9)) if last is not None else 1.0 / 50.0
        self._last_tick_ns = now_ns
        clutch = self.clutch
        with self._clock_lock:
            clock, self._clock = self._clock, None
        clutch.interlock.clock_sample(clock)
        info = self._camera.take()
        if info is not None:
            self._input_source = info.input_source
        for state in self._robot.drain():
            ready_again = clutch.robot(now_ns, state)
            if ready_again is not None:
                self.lookahead.reset()  # the gait stands up from neutral
            self._publish(ready_again, now_ns)
        for g in self._gestures.drain():
            self.pairer.add_gesture(g)
            self._last_input_ns = now_ns
            clutch.interlock.frame(now_ns, g.header.origin_stamp_ns)
        for p in self._poses.drain():
            self.pairer.add_pose(p)
        for frame in self.pairer.ready(now_ns):
            self._publish(clutch.frame(frame, now_ns), now_ns)
        for confirm in self._confirms.drain():
            why = clutch.confirm(confirm)
            src = confirm.header.source
            if why:
                log.info("preview confirm from %s not taken: %s", src, why)
            else:
                log.info("preview of engagement %d confirmed by %s", confirm.engagement, src)
        out = clutch.tick(now_ns, dt)
        if (
            out is None
            and clutch.state.phase is not ModePhase.ACTIVE
            and now_ns >= self._next_hold_ns
        ):
            out = clutch.hold()
        self._publish(out, now_ns)
        tuning = self.gait.take()
        if tuning is not None:  # the gait's live settings: the preview predicts with them
            self.lookahead.predictor.retune(tuning)
            log.info("preview follows the gait's settings: %s", tuning)
        self.lookahead.follow(clutch.commanded, dt)
        self._preview(now_ns)
        blocked = clutch.interlock.blocked(now_ns) or clutch.refused
        if now_ns >= self._next_state_ns or blocked != self._blocked or clutch.changed:
            self._blocked = blocked
            self._publish_state(now_ns)

    # --- output ----------------------------------------------------------------------
    def _publish(self, out: Stop | Drive | None, now_ns: int) -> None:
        if out is None:
            return
        stop = isinstance(out, Stop)
        self.bus.publish(
            keys.BODY_COMMAND,
            BodyCommand(
                header=self.header(out.origin_stamp_ns),
                ttl_ms=self.s.hold_ttl_ms if stop else self.s.command_ttl_ms,
                stop=stop,
                input_source=self._input_source,
                **out.motion.as_fields(),
            ),
        )
        if stop:
            self._next_hold_ns = now_ns + int(self.s.hold_period_s * 1e9)
        if self.clutch.changed:  # a transition: its state goes out at once
            self._publish_state(now_ns)

    def _preview(self, now_ns: int) -> None:
        """The predicted body path while driving or held: the would-be command's over
        ``preview_horizon_s`` while held, the live one's over ``lookahead_s`` (0: none);
        at once when the hold begins or ends, else every ``preview_period_s``."""
        c, s = self.clutch, self.s
        active = c.state.phase is ModePhase.ACTIVE
        holding = c.gate.holding and active
        changed = holding != self._was_holding
        self._was_holding = holding
        horizon = s.preview_horizon_s if holding else s.lookahead_s
        if not active or horizon <= 0.0 or (now_ns < self._next_preview_ns and not changed):
            return
        self._next_preview_ns = now_ns + int(s.preview_period_s * 1e9)
        dt = max(s.preview_dt_s, horizon / (PATH_POINTS - 1))
        t = c.target
        info = {
            "preview": c.gate.previewing,
            "holding": holding,
            "engagement": c.gate.engagement,
            "still_s": round(c.gate.still_s, 3),
            "confirm_still_s": s.preview_still_s,
            "vx_mps": t.vx_mps,
            "vy_mps": t.vy_mps,
            "yaw_rate_rps": t.yaw_rate_rps,
            "pose": (t.x_m, t.y_m, t.z_m, t.roll_rad, t.pitch_rad, t.yaw_rad),
        }
        job = self.lookahead.job(c.mapper_in_use, c.commanded, t, horizon, dt, info)
        if self._worker is not None:
            self._worker.submit(job)
        else:
            self._publish_preview(job, job.run())

    def _publish_preview(self, job: PathJob, path: BodyPath) -> None:
        self.bus.publish(
            keys.PREVIEW,
            CommandPreview(
                header=self.header(),
                dt_s=job.dt,
                positions_m=[(float(x), float(y), float(z)) for x, y, z in path.position],
                rpy_rad=[(float(r), float(p), float(y)) for r, p, y in path.rpy],
                joints_end_rad=[float(q) for q in path.joints_end],
                **job.info,
            ),
        )

    def _mode_state(self) -> ModeState:
        c = self.clutch
        return ModeState(
            header=self.header(),
            mode=c.state.mode,
            phase=c.state.phase,
            active=c.state.phase is ModePhase.ACTIVE,
            last_gesture=c.last_gesture,
            reason=c.reason[:200],
            transitions=c.transitions,
            blocked=self._blocked[:200],
            no_depth=c.no_depth,
        )

    def _publish_state(self, now_ns: int) -> None:
        self.clutch.changed = False
        self._state_msg = self._mode_state()
        self.bus.publish(keys.MODE_STATE, self._state_msg)
        self._next_state_ns = now_ns + int(self.s.state_period_s * 1e9)

    def health(self) -> tuple[HealthStatus, str]:
        last, now = self._last_input_ns, self._last_tick_ns
        if last is None or now is None or now - last > 1e9:
            return HealthStatus.DEGRADED, f"{self.state}: no gesture input"
        il = self.clutch.interlock
        latency = il.latency_ms(now)
        clock = il.clock
        measures = (
            f"landmarks {il.input_hz(now):.1f} Hz, camera to command "
            + (f"{latency:.0f} ms" if latency is not None else "-")
            + ", clock offset "
            + (f"{clock.offset_ms:+.1f} ms (rtt {clock.rtt_ms:.1f})" if clock else "unmeasured")
        )
        unsafe = il.unsafe(now)
        if unsafe:
            return HealthStatus.DEGRADED, f"{self.state}: cannot drive: {unsafe}; {measures}"
        blocked = f"; cannot engage: {self._blocked}" if self._blocked else ""
        gait = "gait settings " + ("from the gait" if self.gait.heard else "not heard: defaults")
        detail = f"{self.state}{blocked}; {measures}; unpaired poses {self.pairer.unpaired}; {gait}"
        return HealthStatus.OK, detail


def main() -> None:
    run_service(lambda bus: ModesService(bus, ModesSettings()), realtime_priority=REALTIME_PRIORITY)
