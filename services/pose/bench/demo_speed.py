"""The default estimator's time on the demo session's own inputs, as the pose service sees them.

    .venv/bin/python services/pose/bench/demo_speed.py [--seconds 40] [--rounds 3]

The demo camera, the gesture service (MediaPipe) and the pose service run in process on a
memory bus for ``--seconds`` of the session at 30 fps; every estimator call's inputs (landmark
pixels, the depth crop, intrinsics, world landmarks, stamp) and every reset are recorded. Then
a fresh estimator replays them ``--rounds`` times, resetting where the service reset it, and
the per-call time is printed. Unlike ``speed.py`` (rendered hands with exact world landmarks)
these are MediaPipe's landmarks of the shipped photos, with the service's own crop.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

from hyperpalm_camera.service import CameraService
from hyperpalm_camera.settings import CameraSettings
from hyperpalm_gesture.service import GestureService
from hyperpalm_gesture.settings import GestureSettings
from hyperpalm_pose import create_estimator
from hyperpalm_pose.service import PoseService
from hyperpalm_pose.settings import PoseSettings
from hyperpalm_runtime.bus import MemoryBus

FPS = 30.0


def record(seconds: float) -> tuple[list[tuple[Any, ...]], set[int]]:
    """(the estimator's calls' arguments, the call indices a reset came before)."""
    bus = MemoryBus("hp1")
    camera = CameraService(bus, CameraSettings(driver="demo", fps=FPS), threaded=False)
    gesture = GestureService(bus, GestureSettings())
    pose = PoseService(bus, PoseSettings())
    calls: list[tuple[Any, ...]] = []
    resets: set[int] = set()
    estimator = pose.estimator
    estimate, reset = estimator.estimate, estimator.reset

    def spy(
        uv: Any, depth_m: Any, k: Any, world_m: Any = None, stamp_s: float | None = None
    ) -> Any:
        calls.append((uv.copy(), None if depth_m is None else depth_m.copy(), k, world_m, stamp_s))
        return estimate(uv, depth_m, k, world_m=world_m, stamp_s=stamp_s)

    def spy_reset() -> None:
        resets.add(len(calls))
        reset()

    estimator.estimate = spy  # type: ignore[method-assign, assignment]
    estimator.reset = spy_reset  # type: ignore[method-assign]
    t0 = time.time_ns()
    for i in range(int(seconds * FPS)):
        now = t0 + int(i * 1e9 / FPS)
        camera.tick(now)
        gesture.tick(now)
        pose.tick(now)
    gesture.close()
    return calls, resets


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=40.0)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    calls, resets = record(args.seconds)
    print(f"{len(calls)} estimator calls recorded, {len(resets)} resets")
    for r in range(args.rounds):
        est = create_estimator("robust")
        times = []
        for i, (uv, depth, k, world, stamp) in enumerate(calls):
            if i in resets:
                est.reset()
            t = time.perf_counter()
            est.estimate(uv, depth, k, world_m=world, stamp_s=stamp)
            times.append(1000 * (time.perf_counter() - t))
        ms = np.array(times)
        print(
            f"round {r + 1}: median {np.median(ms):.2f} ms, p90 {np.percentile(ms, 90):.2f}, "
            f"p99 {np.percentile(ms, 99):.2f} over {len(ms)} calls"
        )


if __name__ == "__main__":
    main()
