"""Cost of publishing the demo's 640x480 colour + depth at 30 fps over real Zenoh (loopback).

A child process runs a Zenoh router on a free loopback port and subscribes to the camera
keys; this process runs the camera service (demo driver) connected to it for ``--seconds``.
Reports the publish path's CPU (process CPU minus the render thread) as % of one core, with
its parts per frame, and a baseline in the same run: copying the frame bytes once.

    .venv/bin/python services/camera/bench/bench_publish.py --seconds 10
"""

from __future__ import annotations

import argparse
import resource
import socket
import subprocess
import sys
import textwrap
import threading
import time

from hyperpalm_camera.service import CameraService
from hyperpalm_camera.settings import CameraSettings
from hyperpalm_runtime.bus import MemoryBus
from hyperpalm_runtime.service import ServiceRunner
from hyperpalm_runtime.settings import RuntimeSettings
from hyperpalm_runtime.zenoh_bus import ZenohBus
from hyperpalm_schemas import encode, keys

ROUTER = textwrap.dedent(
    """
    import json, sys, threading, zenoh
    conf = zenoh.Config()
    conf.insert_json5("mode", '"router"')
    conf.insert_json5("listen/endpoints", json.dumps([sys.argv[1]]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    s = zenoh.open(conf)
    counts = {"n": 0, "bytes": 0}
    lock = threading.Lock()
    def on(sample):
        with lock:
            counts["n"] += 1
            counts["bytes"] += len(sample.payload)
    sub = s.declare_subscriber("hyperpalm/hp1/camera/**", on)
    print("ready", flush=True)
    sys.stdin.readline()
    print(counts["n"], counts["bytes"], flush=True)
    s.close()
    """
)


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def cpu_s() -> float:
    u = resource.getrusage(resource.RUSAGE_SELF)
    return u.ru_utime + u.ru_stime


def per_frame_ms(fn: object, frames: int) -> float:
    t0 = time.thread_time()
    for _ in range(frames):
        fn()  # type: ignore[operator]
    return (time.thread_time() - t0) / frames * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seconds", type=float, default=10.0)
    args = parser.parse_args()
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    router = subprocess.Popen(
        [sys.executable, "-c", ROUTER, endpoint],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    assert router.stdout is not None and router.stdin is not None
    router.stdout.readline()
    bus = ZenohBus(RuntimeSettings(zenoh_mode="peer", zenoh_connect=[endpoint]))
    svc = CameraService(bus, CameraSettings(driver="demo"))
    runner = ServiceRunner(svc)
    time.sleep(1.0)  # let the session settle and the first frames flow
    src = svc.source
    c0, g0, n0, t0 = cpu_s(), src.grab_s, src.captured, time.monotonic()
    loop_cpu: list[float] = []

    def run() -> None:
        t = time.thread_time()
        runner.run()
        loop_cpu.append(time.thread_time() - t)

    thread = threading.Thread(target=run)
    thread.start()
    time.sleep(args.seconds)
    c1, g1, n1, t1 = cpu_s(), src.grab_s, src.captured, time.monotonic()
    runner.stop()
    thread.join()
    bus.close()
    router.stdin.write("\n")
    router.stdin.flush()
    received, nbytes = (int(v) for v in router.stdout.readline().split())
    router.wait()

    wall = t1 - t0
    frames = n1 - n0
    publish_cpu = (c1 - c0) - (g1 - g0)
    print(
        f"{frames} frames in {wall:.1f} s = {frames / wall:.1f} fps; router received {received}"
        f" messages, {nbytes / 1e6:.0f} MB (all of the run)"
    )
    print(
        f"render (demo source, excluded): {(g1 - g0) / frames * 1e3:.2f} ms/frame,"
        f" {(g1 - g0) / wall * 100:.1f} % of one core"
    )
    print(
        f"publish path (process CPU - render): {publish_cpu / frames * 1e3:.2f} ms/frame,"
        f" {publish_cpu / wall * 100:.1f} % of one core  [goal <= 10 %]"
    )
    loop = loop_cpu[0]  # the service loop thread: tick, build messages, encode, put
    print(
        f"  service loop thread {loop / frames * 1e3:.2f} ms/frame; Zenoh's I/O threads and the"
        f" rest {(publish_cpu - loop) / frames * 1e3:.2f} ms/frame"
    )

    # Parts, timed on this thread with the same frames.
    cap = svc.driver.grab()
    assert cap is not None and cap.depth is not None
    mem = MemoryBus()
    CameraService(mem, svc.settings, svc.driver, svc.intrinsics, threaded=False).publish(cap)
    msgs = (mem.messages(keys.COLOR)[0], mem.messages(keys.DEPTH)[0])
    payloads = [encode(m) for m in msgs]
    bus2 = ZenohBus(RuntimeSettings(zenoh_mode="peer", zenoh_connect=[endpoint]))
    svc2 = CameraService(bus2, svc.settings, svc.driver, svc.intrinsics, threaded=False)
    key_c, key_d = keys.COLOR.key("hp1"), keys.DEPTH.key("hp1")
    n = 300
    publish_ms = per_frame_ms(lambda: svc2.publish(cap), n)
    encode_ms = per_frame_ms(lambda: [encode(m) for m in msgs], n)

    def put_both() -> None:
        bus2.put_raw(key_c, payloads[0])
        bus2.put_raw(key_d, payloads[1])

    put_ms = per_frame_ms(put_both, n)
    arrays = (cap.color, cap.depth)
    copy_ms = per_frame_ms(lambda: [a.tobytes() for a in arrays], n)
    final_copy_ms = per_frame_ms(lambda: [bytes(bytearray(len(p))) for p in payloads], n)
    bus2.close()
    mb = sum(map(len, payloads)) / 1e6
    print(
        f"parts on this thread, ms/frame for colour+depth ({mb:.2f} MB): publish {publish_ms:.3f}"
        f" (encode {encode_ms:.3f}, put {put_ms:.3f}, the rest is building the models)"
    )
    print(
        f"baseline, one copy of the pixels: {copy_ms:.3f} ms/frame; encode / baseline ="
        f" {encode_ms / copy_ms:.1f}x, publish / baseline = {publish_ms / copy_ms:.1f}x"
    )
    print(f"of encode, the final bytes(bytearray) copy + allocation: {final_copy_ms:.3f} ms/frame")
    svc.driver.close()


if __name__ == "__main__":
    main()
