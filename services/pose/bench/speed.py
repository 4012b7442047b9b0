"""Estimator time per frame on this machine, against a baseline measured in the same run.

    .venv/bin/python services/pose/bench/speed.py

The baseline is the service's own per-frame chore: converting a 640x480 uint16 depth frame to
float32 metres (``DepthFrame.metres()``). Goal: the estimator takes <= 2 ms per frame.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from hyperpalm_pose import PoseEstimator, create_estimator
from hyperpalm_pose.geometry import R_REF
from hyperpalm_pose.sim.posed import PosedHand
from hyperpalm_pose.sim.render import D435, SensorModel
from hyperpalm_schemas.rotations import axis_rotation

REPEATS = 300


def timed(fn: Callable[[int], object], n: int = REPEATS) -> tuple[float, float]:
    """(median, 10th percentile) milliseconds per call."""
    times = []
    for i in range(n):
        t = time.perf_counter()
        fn(i)
        times.append(1000 * (time.perf_counter() - t))
    return float(np.median(times)), float(np.percentile(times, 10))


def main() -> None:
    rng = np.random.default_rng(0)
    hands = [
        PosedHand(
            axis_rotation(0, rng.uniform(-0.5, 0.5)) @ R_REF,
            np.array([0.0, 0.0, z]),
            SensorModel(),
            s,
        )
        for s, z in enumerate(np.linspace(0.4, 0.8, 8))
    ]
    raw = [np.round(h.depth / 0.001).astype(np.uint16) for h in hands]
    base_med, _base_p10 = timed(lambda i: raw[i % 8].astype(np.float32) * np.float32(0.001))
    print(f"baseline (uint16 -> float32 metres, 640x480): {base_med:.3f} ms median")
    print("| estimator | median ms | p10 ms | x baseline | <= 2 ms |")
    print("|---|---|---|---|---|")
    # The service passes MediaPipe's world landmarks with depth too (robust's checks and shape
    # fit use them); without them robust skips the shape fit.
    for method, name, world in (
        ("paper", "paper", False),
        ("robust", "robust (with world landmarks, as in the service)", True),
        ("robust", "robust, no world landmarks", False),
    ):
        est = create_estimator(method)

        def run(i: int, e: PoseEstimator = est, w: bool = world) -> object:
            h = hands[i % 8]
            return e.estimate(h.uv, h.depth, D435, world_m=h.world if w else None)

        med, p10 = timed(run)
        ok = "yes" if med <= 2.0 else "NO"
        print(f"| {name} | {med:.2f} | {p10:.2f} | {med / base_med:.1f} | {ok} |")
    est = create_estimator("robust")
    med, p10 = timed(
        lambda i: est.estimate(hands[i % 8].uv, None, D435, world_m=hands[i % 8].world)
    )
    ok = "yes" if med <= 2.0 else "NO"
    print(f"| robust, no depth | {med:.2f} | {p10:.2f} | {med / base_med:.1f} | {ok} |")


if __name__ == "__main__":
    main()
