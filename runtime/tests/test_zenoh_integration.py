"""Real Zenoh on loopback: two processes exchange every message type."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest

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
