"""The preview's worker: a prediction run in the child process is the prediction run here."""

from __future__ import annotations

import copy
import os
import threading

import numpy as np

from hyperpalm_modes.lookahead import Lookahead, PathJob, PathWorker
from hyperpalm_modes.mapping import Mapper, Motion
from hyperpalm_modes.settings import ModesSettings
from hyperpalm_robot.prediction import BodyPath


def walking_job() -> PathJob:
    look = Lookahead()
    for _ in range(10):  # the shadow has been walking forward for half a second
        look.follow(Motion(vx_mps=0.1), 0.05)
    target = Motion(vx_mps=0.15, yaw_rate_rps=0.3, z_m=0.01, pitch_rad=0.05)
    return look.job(Mapper(ModesSettings()), Motion(vx_mps=0.1), target, 1.0, 0.05, {"n": 1})


def test_the_child_process_predicts_the_same_path_as_this_process() -> None:
    job = walking_job()
    here = copy.deepcopy(job).run()  # a run advances the job's shadow
    got: list[tuple[PathJob, BodyPath]] = []
    done = threading.Event()

    def on_path(j: PathJob, path: BodyPath) -> None:
        got.append((j, path))
        done.set()

    worker = PathWorker(on_path, in_child=True)
    try:
        assert worker.child_pid is not None and worker.child_pid != os.getpid()
        worker.submit(job)
        assert done.wait(60.0), "no path from the child"
    finally:
        worker.close()
    ((j, path),) = got
    assert j is job  # the path is handed back with the job it answers (its info)
    np.testing.assert_allclose(path.position, here.position, atol=1e-12)
    np.testing.assert_allclose(path.rpy, here.rpy, atol=1e-12)
    np.testing.assert_allclose(path.joints_end, here.joints_end, atol=1e-12)
    assert np.ptp(path.position[:, 0]) > 0.05  # it walked: not a path of zeros
    assert worker._proc is not None and not worker._proc.is_alive()  # closed with the worker


def test_a_failed_prediction_in_the_child_does_not_stop_the_next() -> None:
    good = walking_job()
    bad = PathJob(good.shadow, good.mapper, good.start, good.target, 1.0, 0.0, {})  # dt 0
    paths: list[BodyPath] = []
    done = threading.Event()

    def on_path(_j: PathJob, path: BodyPath) -> None:
        paths.append(path)
        done.set()

    worker = PathWorker(on_path, in_child=True)
    try:
        worker.submit(bad)
        worker.submit(good)  # may replace the bad one before it is sent: either way one path
        assert done.wait(60.0)
    finally:
        worker.close()
    assert len(paths) == 1
