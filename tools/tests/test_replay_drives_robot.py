"""A recording of the demo, made and replayed with the ``hyperpalm`` command only: replayed
into freshly started modes + gait + servo_bridge (sim), it engages and walks the robot; its
colour frames (stored as JPEG), replayed into a fresh gesture service, give the same gestures.

Slow (the whole pipeline, twice): about three minutes on a loaded two-core machine."""

from __future__ import annotations

import collections
import json
import re
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from hyperpalm_runtime.testing import loopback_router, peer_env
from hyperpalm_tools.launcher import by_name

pytestmark = [
    pytest.mark.integration,
    pytest.mark.skipif(
        not {"camera", "gesture", "pose", "modes", "gait", "servo_bridge"} <= set(by_name()),
        reason="needs the whole pipeline installed",
    ),
]
HP = [sys.executable, "-m", "hyperpalm_tools"]
RECORD_S = 60.0
"""Longer than the demo session's 50 s loop by more than its linear part up to the first walk
(One, Open, towards the camera: 7.5 s), so the recording has a whole walk wherever it starts."""
LOADED_MACHINE_MODES = {
    "HYPERPALM_MODES_MIN_INPUT_HZ": "2",
    "HYPERPALM_MODES_MAX_LATENCY_MS": "1500",
    "HYPERPALM_MODES_MAX_AGE_S": "1.0",
    "HYPERPALM_MODES_MAX_ORIGIN_AGE_S": "2.0",
    "HYPERPALM_MODES_PAIR_WAIT_S": "0.5",
    "HYPERPALM_MODES_HAND_LOST_TIMEOUT_S": "1.5",
    "HYPERPALM_MODES_GESTURE_NONE_TIMEOUT_S": "1.5",
    "HYPERPALM_MODES_LOW_QUALITY_TIMEOUT_S": "1.5",
}


class Session:
    def __init__(self, endpoint: str, tmp: Path) -> None:
        self.env = {
            **peer_env(endpoint),
            "HYPERPALM_CAMERA_DRIVER": "demo",
            "HYPERPALM_SERVO_BRIDGE_DRIVER": "sim",
            "MUJOCO_GL": "egl",
        }
        self.tmp = tmp
        self.procs: list[subprocess.Popen[str]] = []

    def start(self, *args: str, out: Path | None = None) -> subprocess.Popen[str]:
        p = subprocess.Popen(
            [*HP, *args],
            env=self.env,
            stdout=open(out, "w") if out else subprocess.DEVNULL,  # noqa: SIM115
            stderr=subprocess.DEVNULL,
            text=True,
        )
        self.procs.append(p)
        return p

    def run(self, *args: str, timeout: float) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [*HP, *args], env=self.env, capture_output=True, text=True, timeout=timeout
        )

    def stop_all(self) -> None:
        for p in self.procs:
            p.terminate()
        for p in self.procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
        self.procs.clear()


def _lines(path: Path) -> list[dict[str, Any]]:
    out = []
    for line in path.read_text().splitlines():
        key, _, body = line.partition(" ")
        if body:
            out.append({"key": key, **json.loads(body)})
    return out


def _wait_lines(path: Path, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if path.exists() and path.stat().st_size > 0:
            return True
        time.sleep(0.5)
    return False


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Path, str, str]]:
    """The demo recorded with ``hyperpalm record`` (defaults), and what the recorder said."""
    tmp = tmp_path_factory.mktemp("demo")
    path = tmp / "demo.mcap"
    with loopback_router() as endpoint:
        s = Session(endpoint, tmp)
        try:
            s.start("up", "camera", "gesture", "pose", "modes", "gait", "servo_bridge",
                    "--no-router")  # fmt: skip
            probe = tmp / "first_gesture.txt"
            s.start("echo", "hyperpalm/hp1/hand/gesture", "--rate", "1", out=probe)
            assert _wait_lines(probe, 240), "the demo pipeline gave no gesture in 4 minutes"
            rec = s.run("record", str(path), "--duration", str(RECORD_S), timeout=RECORD_S + 120)
            assert rec.returncode == 0, rec.stderr
        finally:
            s.stop_all()
    yield path, rec.stderr, endpoint


def test_demo_recording_is_compact(recording: tuple[Path, str, str]) -> None:
    path, said, _ = recording
    m = re.search(r"([\d.]+) MB per minute", said)
    assert m, said
    print(said.strip())
    assert float(m.group(1)) < 40.0
    assert path.stat().st_size / 1e6 < 40.0 * RECORD_S / 60 * 1.2


def test_replayed_demo_engages_and_walks_a_fresh_robot(
    recording: tuple[Path, str, str], tmp_path: Path
) -> None:
    path, _said, _ = recording
    with loopback_router() as endpoint:
        s = Session(endpoint, tmp_path)
        try:
            # The recording keeps the latencies and rates the demo had where it was made; on
            # a loaded two-core machine that is ~5 Hz and ~250 ms, so modes is told to accept
            # them (its defaults want 15 Hz and 150 ms).
            s.env.update(LOADED_MACHINE_MODES)
            s.start("up", "modes", "gait", "servo_bridge", "--no-router")
            body, states = tmp_path / "body.txt", tmp_path / "states.txt"
            s.start("echo", "hyperpalm/hp1/robot/body_state", "--rate", "5", out=body)
            s.start("echo", "hyperpalm/hp1/modes/state", out=states)
            assert _wait_lines(body, 180), "the simulated robot never reported its body"
            assert _wait_lines(states, 60), "modes never reported its state"
            time.sleep(3.0)  # the servo bridge's start-up ramp
            hand = ("hyperpalm/hp1/hand/**", "hyperpalm/hp1/camera/info")
            rep = s.run("replay", str(path), "--keys", *hand, "--warmup", "5",
                        timeout=RECORD_S + 120)  # fmt: skip
            assert rep.returncode == 0, rep.stderr
            time.sleep(2.0)
        finally:
            s.stop_all()
    phases = [(m["phase"], m["active"], m["mode"]) for m in _lines(states)]
    assert any(active for _p, active, _m in phases), phases
    xy = [(m["position_m"][0], m["position_m"][1]) for m in _lines(body)]
    travelled = max(((x - xy[0][0]) ** 2 + (y - xy[0][1]) ** 2) ** 0.5 for x, y in xy)
    print(f"replay: modes went through {sorted(set(phases))}; the robot moved {travelled:.3f} m")
    assert travelled > 0.05, xy[:: max(1, len(xy) // 20)]


def test_replayed_colour_gives_the_same_gestures(
    recording: tuple[Path, str, str], tmp_path: Path
) -> None:
    path, _said, _ = recording
    recorded = tmp_path / "recorded.txt"
    with loopback_router() as endpoint:
        s = Session(endpoint, tmp_path)
        # The gestures as recorded: the replay sends them alone to a listener.
        s.start("echo", "hyperpalm/hp1/hand/gesture", out=recorded)
        time.sleep(2.0)
        rep = s.run("replay", str(path), "--keys", "hyperpalm/hp1/hand/gesture", "--speed", "0",
                    "--warmup", "5", timeout=120)  # fmt: skip
        assert rep.returncode == 0, rep.stderr
        time.sleep(2.0)
        s.stop_all()
    again = tmp_path / "again.txt"
    with loopback_router() as endpoint:
        s = Session(endpoint, tmp_path)
        try:
            s.start("run", "gesture")
            s.start("echo", "hyperpalm/hp1/hand/gesture", out=again)
            probe = tmp_path / "health.txt"
            s.start("echo", "hyperpalm/hp1/health/gesture", out=probe)
            assert _wait_lines(probe, 240), "the gesture service did not start"
            # A busy gesture service takes the latest frame and skips the rest; replayed at
            # 0.4x it sees (nearly) every frame, so most of those the live one saw.
            rep = s.run("replay", str(path), "--keys", "hyperpalm/hp1/camera/**", "--warmup", "5",
                        "--end", "20", "--speed", "0.4", timeout=180)  # fmt: skip
            assert rep.returncode == 0, rep.stderr
            time.sleep(3.0)
        finally:
            s.stop_all()
    before = {m["frame_seq"]: m["raw_label"] for m in _lines(recorded)}
    after = {m["frame_seq"]: m["raw_label"] for m in _lines(again)}
    common = sorted(set(before) & set(after))
    same = sum(before[f] == after[f] for f in common)
    print(f"gestures: {len(before)} recorded, {len(after)} from the replay, {len(common)} frames "
          f"in both, {same} the same ({same / max(1, len(common)):.1%})")  # fmt: skip
    assert len(common) >= 10  # a loaded machine: ~2 gestures a second from the replay
    assert same >= 0.9 * len(common)
    # Every gesture the recording showed for more than a moment comes back from the replay; a
    # single frame on a class boundary may tip the other way (1 of 581 once, under load).
    held = {g for g in set(before.values()) if sum(before[f] == g for f in common) >= 3}
    assert held <= {after[f] for f in common}, (held, collections.Counter(after.values()))
