"""Do recorded colour frames give the gestures the live ones did? By JPEG quality, in process.

    nice -n 10 python bench/record_gestures.py [--seconds 50] [--fps 10] [--qualities 50,60,70]

The demo session's frames (the camera service with its demo driver, in simulated time) go
to a gesture service as sent (bgr8), and through the recorder (``McapRecorder`` with that
JPEG quality, then ``read_recording``) to a fresh gesture service. Both see every frame in
order, so they differ only by what the recording did to the pixels. Prints, per quality,
the share of frames with the same raw gesture and hand detection, and the landmarks'
mean and worst pixel distance where both saw a hand. ``--sensor-noise`` as in
``record_size.py``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record_size import NoisyDriver  # a sibling bench script


def frames(seconds: float, fps: float, sigma: float) -> list[tuple[int, bytes]]:
    """(stamp, payload) of the demo's colour frames, ``fps`` a second of session time."""
    from hyperpalm_camera.drivers.demo import DemoDriver
    from hyperpalm_camera.service import CameraService
    from hyperpalm_camera.settings import CameraSettings
    from hyperpalm_runtime.bus import MemoryBus
    from hyperpalm_schemas import keys

    settings = CameraSettings(driver="demo", fps=fps, width=640, height=480)
    driver = NoisyDriver(DemoDriver(settings), sigma)
    bus = MemoryBus()
    service = CameraService(bus, settings, driver, driver.open(), threaded=False)
    color = keys.COLOR.key(bus.robot)
    out = []
    for i in range(int(seconds * fps)):
        t = 1_800_000_000_000_000_000 + int(i * 1e9 / fps)
        service.tick(t)
        out += [(t, p) for k, p in bus.sent if k == color]
        bus.sent.clear()
    return out


def gestures(payloads: list[bytes]) -> dict[int, tuple[str, bool, np.ndarray | None]]:
    """Per colour frame seq: raw label, hand seen, landmarks (px), from a fresh service."""
    from hyperpalm_gesture.service import GestureService
    from hyperpalm_gesture.settings import GestureSettings
    from hyperpalm_runtime.bus import MemoryBus
    from hyperpalm_schemas import keys

    bus = MemoryBus(max_future_ms=0)
    service = GestureService(bus, GestureSettings())
    key = keys.COLOR.key(bus.robot)
    for i, p in enumerate(payloads):
        bus.put_raw(key, p)
        service.tick(i)
    service.close()
    lms = {m.frame_seq: m for m in bus.messages(keys.LANDMARKS)}
    out = {}
    for g in bus.messages(keys.GESTURE):
        lm = lms.get(g.frame_seq)
        pts = np.asarray(lm.points_px) if lm is not None and lm.points_px is not None else None
        out[g.frame_seq] = (str(g.raw_label), g.hand_present, pts)
    return out


def through_recorder(sent: list[tuple[int, bytes]], quality: int, tmp: Path) -> list[bytes]:
    from hyperpalm_schemas import keys
    from hyperpalm_tools.mcap_io import McapRecorder, RecordOptions, read_recording

    path = tmp / f"q{quality}.mcap"
    key = keys.COLOR.key("hp1")
    with open(path, "wb") as f:
        rec = McapRecorder(f, RecordOptions(jpeg_quality=quality, json_channels=False))
        for t, p in sent:
            rec.write(key, p, log_time_ns=t)
        rec.finish()
    return [m.payload for m in read_recording(path)]


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=50.0, help="of the demo session")
    p.add_argument("--fps", type=float, default=10.0)
    p.add_argument("--qualities", default="50,60,70")
    p.add_argument("--sensor-noise", type=float, default=0.0)
    a = p.parse_args(argv)
    sent = frames(a.seconds, a.fps, a.sensor_noise)
    live = gestures([pl for _t, pl in sent])
    labels = sorted({v[0] for v in live.values()})
    print(f"{len(sent)} frames, sensor noise {a.sensor_noise:g}; live raw gestures: {labels}")
    with tempfile.TemporaryDirectory() as tmp:
        for q in (int(x) for x in a.qualities.split(",")):
            again = gestures(through_recorder(sent, q, Path(tmp)))
            common = sorted(set(live) & set(again))
            same = sum(live[s][0] == again[s][0] for s in common)
            hand = sum(live[s][1] == again[s][1] for s in common)
            dist = []
            for s in common:
                before, after = live[s][2], again[s][2]
                if before is not None and after is not None:
                    dist.append(float(np.linalg.norm(before - after, axis=1).mean()))
            worst = max(dist) if dist else 0.0
            print(
                f"JPEG {q}: same raw gesture {same}/{len(common)} ({same / len(common):.1%}), "
                f"hand seen alike {hand}/{len(common)}; landmarks {np.mean(dist):.2f} px mean, "
                f"{worst:.2f} px worst frame"
            )


if __name__ == "__main__":
    main()
