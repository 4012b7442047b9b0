"""What the console costs per second of a 30 fps session, against encoding the JPEGs alone.

    .venv/bin/python services/console/bench/bench_console.py

Feeds the scripted session (every topic, 640x480 BGR hand frames at 30 fps, 320x240 JPEG robot
frames) through a MemoryBus into ConsoleService.tick at its 30 Hz rate, without a server, and
times it. The baseline, measured in the same run, is cv2.imencode of the hand frames at the
console's video rate: the part no console can avoid.
"""

from __future__ import annotations

import json
import time

from hyperpalm_console.service import ConsoleService
from hyperpalm_console.settings import ConsoleSettings
from hyperpalm_console.testing import frame_messages, hand_image
from hyperpalm_console.video import encode_jpeg
from hyperpalm_runtime import MemoryBus

SECONDS = 10
FPS = 30
T0 = 1_800_000_000 * 10**9


def run_console(settings: ConsoleSettings) -> tuple[float, int]:
    """CPU seconds spent in tick() for SECONDS of session time, and the state's JSON size."""
    bus = MemoryBus()
    svc = ConsoleService(bus, settings, serve=False)
    period = 10**9 // FPS
    frames = [frame_messages(i, T0, period) for i in range(FPS * SECONDS)]
    spent = 0.0
    for i, stages in enumerate(frames):
        for topic, msg, params in stages:
            bus.publish(topic, msg, **params)
        t = time.process_time()
        svc.tick(T0 + i * period + 45_000_000)
        spent += time.process_time() - t
    return spent, len(json.dumps(svc.last_state, separators=(",", ":")))


def run_baseline(settings: ConsoleSettings) -> float:
    images = [hand_image(i) for i in range(int(settings.video_fps * SECONDS))]
    t = time.process_time()
    for img in images:
        encode_jpeg(img, settings.jpeg_quality, settings.max_video_width)
    return time.process_time() - t


def main() -> None:
    settings = ConsoleSettings()
    run_console(settings)  # warm up imports and caches
    console_s, state_bytes = run_console(settings)
    baseline_s = run_baseline(settings)
    print(
        f"session: {SECONDS} s at {FPS} fps, video {settings.video_fps} fps, "
        f"state {settings.state_hz} Hz"
    )
    print(f"console tick CPU: {console_s:.3f} s = {100 * console_s / SECONDS:.1f} % of one core")
    print(
        f"baseline (JPEG encoding only): {baseline_s:.3f} s "
        f"= {100 * baseline_s / SECONDS:.1f} % of one core"
    )
    print(f"ratio console / baseline: {console_s / baseline_s:.2f}")
    print(
        f"state message: {state_bytes} bytes of JSON "
        f"= {state_bytes * settings.state_hz / 1e3:.1f} kB/s per browser"
    )


if __name__ == "__main__":
    main()
