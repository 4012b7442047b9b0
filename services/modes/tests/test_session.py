"""A recorded gesture and pose session replayed through the real service gives the expected
command sequence: on a MemoryBus with a simulated clock, and over Zenoh on loopback."""

from __future__ import annotations

import threading
import time

import pytest
from modes_session import (
    CLOSE_SEQ,
    FIXTURE,
    FRAME_NS,
    Replay,
    build_session,
    check,
    replay_memory,
)

from hyperpalm_modes.service import ModesService
from hyperpalm_modes.settings import ModesSettings
from hyperpalm_runtime.service import ServiceRunner
from hyperpalm_runtime.testing import loopback_router, peer_settings, wait_for
from hyperpalm_schemas import ModeState, keys
from hyperpalm_tools.mcap_io import read_recording, replay


def test_committed_recording_is_the_scripted_session() -> None:
    assert [(m.key, m.payload) for m in read_recording(FIXTURE)] == [
        (m.key, m.payload) for m in build_session()
    ]


def test_replay_on_a_memory_bus_gives_the_expected_commands() -> None:
    r = replay_memory()
    check(r, lambda a, b: abs(a - b) < 1e-9)
    # Close arrives 5 ms after its capture; the stop goes out on the very next 50 Hz tick.
    arrival = CLOSE_SEQ * FRAME_NS + 5_000_000
    t_stop = next(t for t, c in r.commands if c.stop and t > arrival - 100_000_000)
    assert arrival <= t_stop < arrival + 20_000_000


def test_replay_is_deterministic() -> None:
    a, b = replay_memory(), replay_memory()
    strip = [(t, c.model_dump(exclude={"header"})) for t, c in a.commands]
    assert strip == [(t, c.model_dump(exclude={"header"})) for t, c in b.commands]


@pytest.mark.integration
def test_replay_over_zenoh_loopback_gives_the_expected_commands() -> None:
    from hyperpalm_runtime.zenoh_bus import ZenohBus

    # A loaded machine may stall a tick or the player: wider input ages and dropout timeouts
    # keep this test about transport (the hand still leaves for 1.3 s at the end).
    settings = ModesSettings(
        max_age_s=0.5,
        max_origin_age_s=0.6,
        hand_lost_timeout_s=0.6,
        gesture_none_timeout_s=0.6,
        min_input_hz=4.0,
        max_latency_ms=600.0,
        pair_wait_s=0.3,  # a pose may trail its gesture by more than a frame under load
    )
    with loopback_router() as endpoint:
        svc_bus = ZenohBus(peer_settings(endpoint))
        player = ZenohBus(peer_settings(endpoint))
        try:
            cmds = player.events(keys.BODY_COMMAND, maxlen=10_000, wake=False)
            states = player.events(keys.MODE_STATE, maxlen=1_000, wake=False)
            svc = ModesService(svc_bus, settings)
            gesture_key = keys.GESTURE.key("hp1")
            assert wait_for(lambda: player.has_subscribers(gesture_key), 10.0)
            assert wait_for(lambda: svc_bus.has_subscribers(keys.MODE_STATE.key("hp1")), 10.0)
            runner = ServiceRunner(svc)
            thread = threading.Thread(target=runner.run, daemon=True)
            thread.start()
            try:
                # The CLI's replay re-times the stamps: the messages look sent now.
                shift = replay(read_recording(FIXTURE), player.put_raw, speed=1.0).shift_ns
                time.sleep(0.5)
                reply = player.query(keys.modes_query_key("hp1"), ModeState, 2.0)
            finally:
                runner.stop()
                thread.join(5.0)
            assert not thread.is_alive()
            got = Replay([(0, c) for c in cmds.drain()], states.drain())
            # A stalled tick advances the slew limiter by at most 0.1 s, so on a loaded machine
            # a ramp may end short of its target: values within 10 % here, exact above.
            check(got, lambda a, b: abs(a - b) <= 0.1 * abs(b) + 1e-9, shift_ns=shift)
            assert reply is not None and reply.phase == "armed" and reply.mode == "angular"
        finally:
            player.close()
            svc_bus.close()
