"""The command preview's look-ahead: where the command in hand takes the robot, by the gait's
own code (``hyperpalm_robot.prediction``), from a shadow of the gait kept in step with the
commands modes sends.

A prediction costs some 20-30 gait steps (5-35 ms on a loaded 2-core machine), so the tick only
takes a ``PathJob`` (a copy of the shadow, under 1 ms) and a worker thread
runs it: the tick, which carries every Close, never waits for a prediction.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from hyperpalm_modes.mapping import VELOCITIES, Mapper, Motion
from hyperpalm_robot.gait_controller import GaitController
from hyperpalm_robot.prediction import BodyPath, BodyPredictor, predict_from

log = logging.getLogger("hyperpalm.modes")
_POSE = ("x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad")
FOLLOW_STEP_S = 0.05
"""The shadow steps at this spacing (the latest command over it): a fifth of the gait's cost."""


def _vectors(m: Motion) -> tuple[np.ndarray, np.ndarray]:
    f = m.as_fields()
    return np.array([f[k] for k in VELOCITIES]), np.array([f[k] for k in _POSE])


@dataclass(frozen=True)
class PathJob:
    """A prediction to run: the shadow as it was, modes' slew from the command now to the
    target, and what to publish with the path (``info``)."""

    shadow: GaitController
    mapper: Mapper
    start: Motion
    target: Motion
    horizon_s: float
    dt: float
    info: dict[str, Any]

    def run(self) -> BodyPath:
        n = max(1, round(self.horizon_s / self.dt))
        velocities, poses = np.zeros((n, 3)), np.zeros((n, 6))
        m = self.start
        for k in range(n):
            m = self.mapper.slew(m, self.target, self.dt)
            velocities[k], poses[k] = _vectors(m)
        return predict_from(self.shadow, velocities, poses, self.horizon_s, self.dt)


class Lookahead:
    """Follows the commands sent; makes prediction jobs for a target command."""

    def __init__(self, predictor: BodyPredictor | None = None) -> None:
        self.predictor = predictor or BodyPredictor()
        self._pending_s = 0.0

    def reset(self) -> None:
        """The robot stands from neutral again (a restart, or ready after an interruption)."""
        self.predictor.reset()
        self._pending_s = 0.0

    def follow(self, sent: Motion, dt: float) -> None:
        """The command in force was ``sent`` for the last ``dt`` s."""
        self._pending_s += max(0.0, dt)
        if self._pending_s >= FOLLOW_STEP_S:
            velocity, pose = _vectors(sent)
            self.predictor.follow(self._pending_s, velocity, pose)
            self._pending_s = 0.0

    def job(
        self,
        mapper: Mapper,
        start: Motion,
        target: Motion,
        horizon_s: float,
        dt: float,
        info: dict[str, Any],
    ) -> PathJob:
        """The body from now if modes slews from ``start`` to ``target`` and the gait obeys:
        only a copy of the shadow here (under a millisecond); ``run`` does the rest."""
        shadow = self.predictor.snapshot()
        return PathJob(shadow, mapper, start, target, horizon_s, dt, info)


class PathWorker:
    """Runs the newest job on a thread and hands the path to ``done``; older jobs are dropped."""

    def __init__(self, done: Callable[[PathJob, BodyPath], None]) -> None:
        self._done = done
        self._job: PathJob | None = None
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="preview", daemon=True)
        self._thread.start()

    def submit(self, job: PathJob) -> None:
        with self._lock:
            self._job = job
        self._wake.set()

    def close(self) -> None:
        self._stop.set()
        self._wake.set()

    def _loop(self) -> None:
        while not self._stop.is_set():
            self._wake.wait(1.0)
            self._wake.clear()
            with self._lock:
                job, self._job = self._job, None
            if job is None or self._stop.is_set():
                continue
            try:
                self._done(job, job.run())
            except Exception as exc:  # the bus closing at shutdown: the next job tries again
                log.debug("preview failed: %s", exc)
