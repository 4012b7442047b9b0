"""Malformed, oversized, wrong-type, out-of-order and replayed messages on every key leave every
service running, are counted, and move nothing: the bridge rejects replayed joint targets, and
a replayed e-stop reset does not clear an e-stop. (Started by the lead as tests/test_malformed.py.)
"""

from __future__ import annotations

import os
import time

import numpy as np
import pytest

from hyperpalm_runtime.testing import loopback_router, peer_env, peer_settings, wait_for
from hyperpalm_runtime.zenoh_bus import ZenohBus
from hyperpalm_schemas import (
    EStopReset,
    Header,
    Health,
    JointTargets,
    Message,
    SafetyState,
    decode,
    encode,
    keys,
)
from hyperpalm_schemas.samples import examples
from hyperpalm_tools.launcher import Launcher, by_name, installed, profile

pytestmark = [pytest.mark.integration, pytest.mark.slow]


def _garbage() -> list[bytes]:
    rng = np.random.default_rng(7)
    valid = encode(examples()[3])
    future = examples()[-1]
    future = future.model_copy(
        update={"header": future.header.model_copy(update={"schema_version": 99})}
    )
    return [
        b"",
        b"HPM1",
        rng.integers(0, 256, 300, dtype=np.uint8).tobytes(),
        valid[: len(valid) // 2],
        valid[:8] + b"\xc1" * 40,
        encode(future),
        b"\x00" * (4 << 20),  # oversized
    ]


def _of_type(message: type[Message], seq: int) -> Message:
    return next(m for m in examples(seq) if isinstance(m, message))


def _wrong_type(topic: keys.Topic[Message]) -> bytes:
    return encode(next(m for m in examples() if not isinstance(m, topic.message)))


def test_garbage_reorders_and_replays_on_every_key() -> None:
    names = [n for n in profile("demo") if installed(by_name()[n])]
    assert names, "no services installed"
    with loopback_router() as endpoint:
        env = {
            **peer_env(endpoint),
            "HYPERPALM_CAMERA_DRIVER": "demo",
            "HYPERPALM_SERVO_BRIDGE_DRIVER": "dry-run",
            "HYPERPALM_CONSOLE_PORT": "0",
        }
        launcher = Launcher(env, out=open(os.devnull, "w"))  # noqa: SIM115
        bus = ZenohBus(peer_settings(endpoint))
        health: dict[str, Health] = {}
        safety: list[SafetyState] = []
        gait_targets: list[bytes] = []

        def on_health(key: str, payload: bytes) -> None:
            h = decode(payload, Health)
            if h.header.source in names:  # not the forged ones this test sends
                health[h.header.source] = h

        def on_safety(key: str, payload: bytes) -> None:
            s = decode(payload, SafetyState)
            if s.header.source == "servo_bridge":
                safety.append(s)

        def on_targets(key: str, payload: bytes) -> None:
            if decode(payload, JointTargets).header.source == "gait":
                gait_targets.append(payload)

        bus.subscribe_raw(keys.HEALTH.pattern("hp1"), on_health)
        bus.subscribe_raw(keys.SAFETY_STATE.pattern("hp1"), on_safety)
        bus.subscribe_raw(keys.JOINT_TARGETS.pattern("hp1"), on_targets)
        try:
            for n in names:
                launcher.start_service(by_name()[n])
            assert wait_for(lambda: set(names) <= set(health), timeout_s=90), (
                f"no health from {set(names) - set(health)}; dead: {launcher.dead()}"
            )
            following = "gait" in names and "servo_bridge" in names
            if following:
                assert wait_for(lambda: bool(safety) and safety[-1].lease_holder != "", 30)
            for topic in keys.TOPICS:
                key = topic.key("hp1", **{p: "x" for p in topic.params})
                for payload in [*_garbage(), _wrong_type(topic)]:
                    bus.put_raw(key, payload)
                newer, older = (
                    encode(_of_type(topic.message, 1000)),
                    encode(_of_type(topic.message, 3)),
                )
                for payload in (newer, older, older, newer):  # out of order, then replayed
                    bus.put_raw(key, payload)
            sent_at = time.time_ns()
            assert wait_for(
                lambda: all(h.header.stamp_ns > sent_at for h in health.values()), timeout_s=20
            ), "some service stopped reporting health after the attack"
            assert launcher.dead() == {}, f"services died: {launcher.dead()}"
            assert sum(h.malformed for h in health.values()) > 0, "nobody counted the garbage"
            if not following:
                return
            # The sample e-stop latched (anyone may stop the robot); the sample reset, stamped
            # years before the latch, must not have cleared it, nor a replay of it now.
            assert wait_for(lambda: safety[-1].estopped, timeout_s=5), safety[-1]
            old = EStopReset(
                header=Header(source="op", seq=1, stamp_ns=sent_at - 10**9),
                confirm=True,
                reason="replayed",
            )
            for _ in range(5):
                bus.put_raw(keys.ESTOP_RESET.key("hp1"), encode(old))
            time.sleep(1.0)
            assert safety[-1].estopped, "a replayed reset cleared the e-stop"
            fresh = EStopReset(
                header=Header.make("op", 2),
                confirm=True,
                reason="fresh",
                latch_id=safety[-1].latch_id,
            )
            bus.publish(keys.ESTOP_RESET, fresh)
            assert wait_for(lambda: not safety[-1].estopped, timeout_s=5), safety[-1]
            assert wait_for(lambda: safety[-1].torque_enabled, timeout_s=10), safety[-1]
            # Replayed joint targets of the lease holder: rejected as old, never followed.
            holder = safety[-1].lease_holder
            rejected = safety[-1].rejected
            # The bridge keeps the latest message per commander, so a replay that the live gait
            # overwrites before the bridge's tick is never even checked (nor followed): keep
            # replaying, faster than the gait publishes, until one is checked and refused.
            captured = gait_targets[-200]
            deadline = time.monotonic() + 10
            while safety[-1].rejected <= rejected and time.monotonic() < deadline:
                bus.put_raw(keys.JOINT_TARGETS.key("hp1"), captured)
                time.sleep(0.002)
            assert safety[-1].rejected > rejected, safety[-1]
            assert safety[-1].lease_holder == holder and not safety[-1].estopped
            assert launcher.dead() == {}, f"services died: {launcher.dead()}"
        finally:
            bus.close()
            launcher.stop()
