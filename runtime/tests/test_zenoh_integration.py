"""Real Zenoh on loopback: two processes exchange every message type; MCAP record/replay."""

from __future__ import annotations

import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from hyperpalm_runtime.mcap_io import McapRecorder, read_recording
from hyperpalm_runtime.testing import loopback_router, peer_env, peer_settings, wait_for
from hyperpalm_runtime.zenoh_bus import ZenohBus
from hyperpalm_schemas import MESSAGE_TYPES, decode, encode, peek_type
from hyperpalm_schemas.samples import same, topic_examples

pytestmark = pytest.mark.integration
HERE = Path(__file__).parent


def _publish_all(bus: ZenohBus, robot: str = "hp1") -> list[tuple[str, bytes]]:
    sent = []
    for topic, msg in topic_examples():
        key = topic.key(robot, **{p: "sample" for p in topic.params})
        payload = encode(msg)
        bus.put_raw(key, payload)
        sent.append((key, payload))
    return sent


def test_two_processes_exchange_every_message_type() -> None:
    with loopback_router() as endpoint:
        child = subprocess.Popen(
            [sys.executable, str(HERE / "echo_peer.py"), endpoint],
            env=peer_env(endpoint),
            stdout=subprocess.PIPE,
            text=True,
        )
        try:
            assert child.stdout is not None and child.stdout.readline().strip() == "ready"
            bus = ZenohBus(peer_settings(endpoint))
            got: dict[str, bytes] = {}
            bus.subscribe_raw("hyperpalm/echo/**", lambda k, p: got.__setitem__(k, p))
            expected: dict[str, bytes] = {}
            deadline = time.monotonic() + 20
            while len(got) < len({k for k, _ in expected.items()}) or not expected:
                for key, payload in _publish_all(bus):
                    expected[key.replace("/hp1/", "/echo/", 1)] = payload
                if wait_for(lambda: set(expected) <= set(got), timeout_s=1.0):
                    break
                assert time.monotonic() < deadline, f"missing: {set(expected) - set(got)}"
            for key, payload in expected.items():
                name = peek_type(payload)
                assert same(
                    decode(got[key], MESSAGE_TYPES[name]), decode(payload, MESSAGE_TYPES[name])
                )
            seen = {peek_type(p) for p in got.values()}
            assert seen == {type(m).__name__ for _, m in topic_examples()}
            bus.close()
        finally:
            child.terminate()
            child.wait(timeout=10)
        assert child.returncode == 0, "the peer exits cleanly on SIGTERM"


def test_mcap_recording_replays_to_identical_messages(tmp_path: Path) -> None:
    path = tmp_path / "session.mcap"
    sent = [(k, p) for k, p in _fake_keys()]
    with open(path, "wb") as f:
        rec = McapRecorder(f)
        for i, (key, payload) in enumerate(sent):
            rec.write(key, payload, log_time_ns=1_000 + i)
        rec.finish()
    back = list(read_recording(path))
    assert [(m.key, m.payload) for m in back] == sent
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    topics = {c.topic for c in summary.channels.values()}
    assert any(t.endswith("/json") for t in topics), "Foxglove-readable JSON channels are written"


def _fake_keys() -> list[tuple[str, bytes]]:
    out = []
    for topic, msg in topic_examples():
        out.append((topic.key("hp1", **{p: "sample" for p in topic.params}), encode(msg)))
    return out


def test_cli_record_then_replay_over_zenoh(tmp_path: Path) -> None:
    path = tmp_path / "cli.mcap"
    with loopback_router() as endpoint:
        env = peer_env(endpoint)
        recorder = subprocess.Popen(
            [sys.executable, "-m", "hyperpalm_runtime", "record", str(path), "--duration", "6"],
            env=env,
            stderr=subprocess.PIPE,
            text=True,
        )
        bus = ZenohBus(peer_settings(endpoint))
        sent = _fake_keys()
        assert wait_for(lambda: all(bus.has_subscribers(k) for k, _ in sent), timeout_s=20)
        for key, payload in sent:
            bus.put_raw(key, payload)
            time.sleep(0.01)
        recorder.wait(timeout=30)
        assert recorder.returncode == 0, recorder.stderr.read() if recorder.stderr else ""
        recorded = list(read_recording(path))
        assert [(m.key, m.payload) for m in recorded] == sent

        got: list[tuple[str, bytes]] = []
        lock = threading.Lock()

        def on(k: str, p: bytes) -> None:
            with lock:
                got.append((k, p))

        bus.subscribe_raw("hyperpalm/hp1/**", on)
        time.sleep(1.0)
        replayer = subprocess.run(
            [
                sys.executable,
                "-m",
                "hyperpalm_runtime",
                "replay",
                str(path),
                "--speed",
                "1",
                "--warmup",
                "2",
            ],
            env=env,
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert replayer.returncode == 0, replayer.stderr
        assert wait_for(lambda: len(got) >= len(sent), timeout_s=10)
        bus.close()
    assert sorted(got) == sorted(sent)
