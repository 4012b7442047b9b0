"""The command preview's look-ahead: where the command in hand takes the robot, by the gait's
own code (``hyperpalm_robot.prediction``), from a shadow of the gait kept in step with the
commands modes sends.

A prediction costs some 20-30 gait steps (5-35 ms on a loaded 2-core machine), so the tick only
takes a ``PathJob`` (a copy of the shadow, under 1 ms) and a worker runs it, in a child process
in the service: the tick, which carries every Close, never waits for a prediction, nor for the
GIL while one runs.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import signal
import threading
from collections.abc import Callable
from dataclasses import dataclass
from multiprocessing.connection import Connection
from multiprocessing.process import BaseProcess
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
    """Runs the newest job and hands the path to ``done``; older jobs are dropped.

    ``in_child`` (the service's default): the prediction runs in a child process, and a thread
    here only sends the job and waits for its path, without the GIL. On a thread of this
    process its 5-35 ms of Python would hold the GIL whenever modes' loop wakes for a frame,
    delaying the frame's command by up to the switch interval at every turn (2-3 ms at the
    tail, every preview period, on a loaded 2-core machine). The child starts while the service
    is built, so it stays ordinary priority in a real-time service (``run_service``)."""

    def __init__(self, done: Callable[[PathJob, BodyPath], None], in_child: bool = False) -> None:
        self._done = done
        self._job: PathJob | None = None
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._conn: Connection | None = None
        self._proc: BaseProcess | None = None
        if in_child:
            ctx = multiprocessing.get_context("spawn")  # no fork of a process with threads
            self._conn, theirs = ctx.Pipe()
            self._proc = ctx.Process(
                target=_serve, args=(theirs,), name="hyperpalm-modes-preview", daemon=True
            )
            self._proc.start()
            theirs.close()
        self._thread = threading.Thread(target=self._loop, name="preview", daemon=True)
        self._thread.start()

    @property
    def child_pid(self) -> int | None:
        """The child process running the predictions (None: they run on a thread here)."""
        return self._proc.pid if self._proc is not None else None

    def submit(self, job: PathJob) -> None:
        with self._lock:
            self._job = job
        self._wake.set()

    def close(self) -> None:
        self._stop.set()
        self._wake.set()
        if self._proc is not None and self._conn is not None:
            self._thread.join(timeout=2.0)
            with contextlib.suppress(OSError, ValueError):
                self._conn.send(None)  # the child's cue to return
            self._proc.join(timeout=2.0)
            if self._proc.is_alive():
                self._proc.terminate()
                self._proc.join(timeout=1.0)
            self._conn.close()

    def _run(self, job: PathJob) -> BodyPath:
        if self._conn is None:
            return job.run()
        self._conn.send(job)
        path = self._conn.recv()
        if not isinstance(path, BodyPath):
            raise RuntimeError(f"the preview process failed: {path}")
        return path

    def _loop(self) -> None:
        while not self._stop.is_set():
            self._wake.wait(1.0)
            self._wake.clear()
            with self._lock:
                job, self._job = self._job, None
            if job is None or self._stop.is_set():
                continue
            try:
                self._done(job, self._run(job))
            except (EOFError, BrokenPipeError) as exc:
                log.warning("preview process gone (%s): previews stop", exc)
                return
            except Exception as exc:  # the bus closing at shutdown: the next job tries again
                log.debug("preview failed: %s", exc)


def _serve(conn: Connection) -> None:
    """The child's loop: a job in, its path (or why it failed) out, until None or EOF."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the service stops it, not a Ctrl-C
    while True:
        try:
            job = conn.recv()
        except (EOFError, OSError):
            return
        if job is None:
            return
        try:
            conn.send(job.run())
        except Exception as exc:
            conn.send(f"{type(exc).__name__}: {exc}")
