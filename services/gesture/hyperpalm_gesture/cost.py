"""What the hand landmarker costs alone, on frames saved from a run: the figure to set the
in-pipeline MediaPipe time against (``hyperpalm bench`` runs this before and after the pipeline).

``python -m hyperpalm_gesture.cost FRAMES.npz --out FILE.json`` loads the frames (``images``:
N×H×W×3 BGR, ``stamps_ms``: capture times), runs the service's landmarker in video mode over
them at the gesture service's niceness, and writes per-frame wall time (as
``HandLandmarks.processing_ms`` counts it: colour convert + landmarker call) and the process's
CPU time over the call (all threads: MediaPipe runs its graph on its own), with the thread
count. MediaPipe's Python Tasks API exposes no thread setting; CPU time near the wall time
means one thread busy at a time.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from hyperpalm_gesture.landmarker import HandLandmarker
from hyperpalm_gesture.settings import GestureSettings
from hyperpalm_runtime.priority import renice_process, thread_ids
from hyperpalm_runtime.stats import dist


def measure(
    images: np.ndarray, stamps_ms: np.ndarray, settings: GestureSettings, passes: int = 1
) -> dict[str, Any]:
    """Wall and process-CPU milliseconds per frame of the landmarker alone (first pass's first
    frame left out: it builds the graph's buffers)."""
    wall: list[float] = []
    cpu: list[float] = []
    detected = 0
    with HandLandmarker.for_settings(settings) as landmarker:
        offset = 0
        span = int(stamps_ms[-1] - stamps_ms[0]) + 1000 if len(stamps_ms) else 0
        for p in range(passes):
            for k, (image, stamp) in enumerate(zip(images, stamps_ms, strict=True)):
                t0, c0 = time.perf_counter(), time.process_time()
                hands = landmarker.detect(np.ascontiguousarray(image), int(stamp) + offset)
                c1, t1 = time.process_time(), time.perf_counter()
                if p == 0 and k == 0:
                    continue
                wall.append((t1 - t0) * 1e3)
                cpu.append((c1 - c0) * 1e3)
                detected += bool(hands)
            offset += span
        threads = len(thread_ids())
    return {
        "frames": len(wall),
        "hands_found": detected,
        "wall_ms": dist(wall),
        "process_cpu_ms": dist(cpu),
        "threads": threads,
        "niceness": os.getpriority(os.PRIO_PROCESS, 0) if hasattr(os, "getpriority") else 0,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m hyperpalm_gesture.cost")
    p.add_argument("frames", type=Path, help=".npz with images (N×H×W×3 BGR) and stamps_ms")
    p.add_argument("--out", type=Path, required=True, help="where to write the JSON result")
    p.add_argument("--passes", type=int, default=1, help="times over the frames")
    args = p.parse_args(argv)
    settings = GestureSettings()
    renice_process(settings.nice)  # as the service runs
    with np.load(args.frames) as data:
        images, stamps = data["images"], data["stamps_ms"]
    result = measure(images, stamps, settings, args.passes)
    args.out.write_text(json.dumps(result) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
