"""Size and CPU of a ``hyperpalm record`` recording at a true 30 Hz, whatever the machine's load.

    nice -n 10 python bench/record_size.py [--seconds 60] [--sensor-noise 2.5]
    git worktree add --detach /tmp/hp-base main     # a baseline to compare against
    nice -n 10 python bench/record_size.py --baseline /tmp/hp-base

The traffic is made in simulated time, so it is what a 30 Hz camera gives however slow the
machine: the camera service with its demo driver (640x480 colour and depth, encoded by the
service as it publishes) ticked at 30 Hz, and every other key as a real 30 Hz recording of the
demo had it (``data/traffic_6s.mcap``: 6 s of the non-camera keys, looped, each message
re-stamped by the replay's own ``live``; cut from seconds 20-26 of a 60 s ``hyperpalm record``
of the demo whose camera reached 30 Hz, every key but ``camera/**``, written with
``RecordOptions(raw=True, json_channels=False, foxglove=False)``). The recorder itself
(``McapRecorder.write``, default options) writes it into an MCAP file, whose size is the
figure.

The demo holds each pose for a while and its colour has no sensor noise, so many frames are
byte-identical and MCAP's chunk compression stores them nearly free; ``--sensor-noise SIGMA``
adds a fresh Gaussian noise of SIGMA grey levels to each colour frame, as a real camera
does, so that every frame costs its own bytes.

Prints MB per minute, then per channel: the payload bytes and the channel compressed alone
(its part of each MCAP chunk, zstd-compressed alone; the shares add up to a little more
than the file, as a chunk's channels compress a little better together). A chunk holds
about 1.5 s, less than the 6 s loop, so a looped message never meets its earlier copy in
one. CPU is the recorder's process time per camera frame (everything it does for 1/30 s of
traffic). ``--baseline`` runs the same traffic through another
checkout's recorder in a subprocess (PYTHONPATH set to its tools) and prints the ratio.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import zstandard
from mcap.reader import make_reader

HERE = Path(__file__).resolve()
TRAFFIC = HERE.with_name("data") / "traffic_6s.mcap"
FPS = 30.0
T0_NS = 1_800_000_000_000_000_000


class NoisyDriver:
    """A camera driver that adds fresh sensor noise to each colour frame of another."""

    def __init__(self, inner: Any, sigma: float, seed: int = 3) -> None:
        self.inner = inner
        self.sigma = sigma
        self.rng = np.random.default_rng(seed)
        self.name, self.paced, self.input_source = inner.name, inner.paced, inner.input_source

    def open(self) -> Any:
        return self.inner.open()

    def grab(self) -> Any:
        capture = self.inner.grab()
        if capture is None or self.sigma <= 0:
            return capture
        noise = self.rng.normal(0.0, self.sigma, capture.color.shape).astype(np.float32)
        noise += capture.color
        color = np.clip(noise, 0, 255, out=noise).astype(np.uint8)
        return dataclasses.replace(capture, color=color)

    def close(self) -> None:
        self.inner.close()


def camera_traffic(seconds: float, sigma: float) -> Iterator[tuple[int, str, bytes]]:
    """(log time, key, payload) of the camera service ticked at 30 Hz in simulated time."""
    from hyperpalm_camera.drivers.demo import DemoDriver
    from hyperpalm_camera.service import CameraService
    from hyperpalm_camera.settings import CameraSettings
    from hyperpalm_runtime.bus import MemoryBus

    settings = CameraSettings(driver="demo", fps=FPS, width=640, height=480)
    driver = NoisyDriver(DemoDriver(settings), sigma)
    bus = MemoryBus()
    service = CameraService(bus, settings, driver, driver.open(), threaded=False)
    for i in range(int(seconds * FPS)):
        t = T0_NS + int(i * 1e9 / FPS)
        service.tick(t)
        for key, payload in bus.sent:
            yield t, key, payload
        bus.sent.clear()


def other_traffic(seconds: float) -> Iterator[tuple[int, str, bytes]]:
    """The non-camera keys of a real 30 Hz recording, looped to ``seconds``, re-stamped."""
    from hyperpalm_tools.mcap_io import live, read_recording

    loop = list(read_recording(TRAFFIC))
    first = loop[0].log_time_ns
    span = loop[-1].log_time_ns - first + int(1e9 / FPS)
    end = T0_NS + int(seconds * 1e9)
    for n in range(int(seconds * 1e9 / span) + 1):
        for m in loop:
            t = T0_NS + n * span + (m.log_time_ns - first)
            if t >= end:
                return
            yield t, m.key, live(m.payload, t)


def merged(seconds: float, sigma: float) -> Iterator[tuple[int, str, bytes]]:
    import heapq

    yield from heapq.merge(
        camera_traffic(seconds, sigma), other_traffic(seconds), key=lambda m: m[0]
    )


def record(path: Path, seconds: float, sigma: float) -> dict[str, Any]:
    """Write the traffic with the recorder's defaults; its CPU (recorder calls only)."""
    from hyperpalm_tools.mcap_io import McapRecorder, RecordOptions

    cpu_ns = 0
    frames = 0
    with open(path, "wb") as f:
        rec = McapRecorder(f, RecordOptions())
        for t, key, payload in merged(seconds, sigma):
            frames += key == "hyperpalm/hp1/camera/color"
            c0 = time.process_time_ns()
            rec.write(key, payload, log_time_ns=t)
            cpu_ns += time.process_time_ns() - c0
        c0 = time.process_time_ns()
        rec.finish()
        cpu_ns += time.process_time_ns() - c0
    if frames != int(seconds * FPS):
        raise RuntimeError(f"the camera gave {frames} frames, not {int(seconds * FPS)}")
    size = path.stat().st_size
    return {
        "seconds": seconds,
        "bytes": size,
        "mb_per_min": size / 1e6 * 60 / seconds,
        "camera_frames": frames,
        "cpu_ms_per_frame": cpu_ns / 1e6 / max(1, frames),
        "channels": channels(path, seconds),
    }


def channels(path: Path, seconds: float) -> list[dict[str, Any]]:
    """Per channel: rate, payload MB per minute, and its share of each chunk compressed alone
    (the file's chunks are time slices, so its messages are grouped by chunk time)."""
    import bisect

    data: dict[tuple[str, str], dict[int, list[bytes]]] = defaultdict(lambda: defaultdict(list))
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        starts = sorted(c.message_start_time for c in summary.chunk_indexes)
        for schema, channel, message in reader.iter_messages():
            name = schema.name if schema else ""
            chunk = bisect.bisect_right(starts, message.log_time)
            data[(channel.topic, f"{channel.message_encoding} {name}")][chunk].append(message.data)
    z = zstandard.ZstdCompressor(level=3)
    rows = []
    per_min = 60 / seconds / 1e6
    for (topic, kind), chunks in data.items():
        msgs = [d for piece in chunks.values() for d in piece]
        alone = sum(len(z.compress(b"".join(piece))) for piece in chunks.values())
        rows.append(
            {
                "topic": topic,
                "kind": kind,
                "hz": len(msgs) / seconds,
                "payload_mb_min": sum(map(len, msgs)) * per_min,
                "alone_mb_min": alone * per_min,
            }
        )
    return sorted(rows, key=lambda r: -r["alone_mb_min"])


def run_side(tree: Path, seconds: float, sigma: float) -> dict[str, Any]:
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(tree / "tools"), str(tree / "schemas")]),
    }
    out = subprocess.run(
        [sys.executable, str(HERE), "--seconds", str(seconds), "--sensor-noise", str(sigma),
         "--json"],
        env=env, capture_output=True, text=True, check=True,
    ).stdout  # fmt: skip
    result: dict[str, Any] = json.loads(out.strip().splitlines()[-1])
    return result


def show(r: dict[str, Any], label: str, top: int) -> None:
    print(
        f"{label}: {r['seconds']:.0f} s at 30 Hz -> {r['bytes'] / 1e6:.1f} MB, "
        f"{r['mb_per_min']:.1f} MB per minute; recorder CPU {r['cpu_ms_per_frame']:.2f} ms "
        f"per camera frame ({r['cpu_ms_per_frame'] * FPS / 10:.1f} % of a core)"
    )
    print(f"  {'MB/min alone':>12} {'payload':>8} {'Hz':>6}  channel")
    for c in r["channels"][:top]:
        print(
            f"  {c['alone_mb_min']:12.2f} {c['payload_mb_min']:8.2f} {c['hz']:6.1f}  "
            f"{c['topic']} ({c['kind']})"
        )


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=60.0)
    p.add_argument("--sensor-noise", type=float, default=0.0, help="colour noise, grey levels")
    p.add_argument("--baseline", type=Path, help="another checkout whose recorder to compare")
    p.add_argument("--top", type=int, default=16, help="channels to list")
    p.add_argument("--json", action="store_true", help="one JSON line (for --baseline)")
    p.add_argument("--keep", type=Path, help="keep the recording here")
    a = p.parse_args(argv)
    if a.baseline is not None:
        base = run_side(a.baseline.resolve(), a.seconds, a.sensor_noise)
        cand = run_side(HERE.parents[1], a.seconds, a.sensor_noise)
        show(base, "baseline", a.top)
        show(cand, "this checkout", a.top)
        print(
            f"this / baseline: size {cand['bytes'] / base['bytes']:.2f}, "
            f"CPU {cand['cpu_ms_per_frame'] / base['cpu_ms_per_frame']:.2f}"
        )
        return
    with tempfile.TemporaryDirectory() as tmp:
        result = record(a.keep or Path(tmp) / "bench.mcap", a.seconds, a.sensor_noise)
    if a.json:
        print(json.dumps(result))
    else:
        show(result, f"sensor noise {a.sensor_noise:g}", a.top)


if __name__ == "__main__":
    main()
