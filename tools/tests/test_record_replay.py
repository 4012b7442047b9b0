"""MCAP record and replay: in-process, and through the CLI over real Zenoh on loopback."""

from __future__ import annotations

import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from hyperpalm_runtime.testing import loopback_router, peer_env, peer_settings, wait_for
from hyperpalm_runtime.zenoh_bus import ZenohBus
from hyperpalm_schemas import encode
from hyperpalm_schemas.samples import topic_examples
from hyperpalm_tools.mcap_io import McapRecorder, read_recording

pytestmark = pytest.mark.integration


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
            [sys.executable, "-m", "hyperpalm_tools", "record", str(path), "--duration", "15"],
            env=env,
            stderr=subprocess.PIPE,
            text=True,
        )
        bus = ZenohBus(peer_settings(endpoint))
        sent = _fake_keys()
        # Generous on a loaded machine: the recorder starts a Python and a Zenoh session first.
        assert wait_for(lambda: all(bus.has_subscribers(k) for k, _ in sent), timeout_s=60)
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
                "hyperpalm_tools",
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
