"""The console's page state, built from scripted messages on a MemoryBus (no server)."""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np
import pytest

from hyperpalm_console.service import ConsoleService
from hyperpalm_console.settings import ConsoleSettings
from hyperpalm_console.testing import frame_messages, hand_image, header, health, safety
from hyperpalm_console.video import FrameGate
from hyperpalm_runtime import MemoryBus
from hyperpalm_schemas import ColorFrame, HealthStatus, keys

T0 = 1_700_000_000 * 10**9  # a fixed past instant: the bus drops messages stamped ahead of now
MS = 1_000_000


def make(**settings: Any) -> tuple[MemoryBus, ConsoleService]:
    bus = MemoryBus("hp1")
    return bus, ConsoleService(bus, ConsoleSettings(**settings), serve=False)


def publish(bus: MemoryBus, stages: list) -> None:
    for topic, msg, params in stages:
        bus.publish(topic, msg, **params)


def test_state_shows_every_panel_value() -> None:
    bus, svc = make()
    publish(bus, frame_messages(0, T0))
    publish(bus, [safety(T0 + 41 * MS)])
    svc.tick(T0 + 50 * MS)
    v = svc.last_state["values"]
    assert v["gesture"]["label"] == "Open" and v["gesture"]["confidence"] == pytest.approx(0.93)
    assert v["mode"]["mode"] == "linear" and v["mode"]["phase"] == "active"
    assert v["hand_pose"]["position_m"] == [0.02, -0.01, 0.45]
    assert v["body_command"]["vx_mps"] == pytest.approx(0.12)
    assert v["safety"]["estopped"] is False
    assert len(v["landmarks"]["points_px"]) == 21
    assert set(svc.last_state["legs"]["chains"]) == {"fl", "fr", "rl", "rr"}
    assert set(svc.last_state["legs"]["target_chains"]) == {"fl", "fr", "rl", "rr"}
    assert v["body_state"]["position_m"][2] == pytest.approx(0.205)
    assert set(svc.last_frames) == {"hand", "robot"}
    assert svc.last_state["ages_ms"]["gesture"] == pytest.approx(26.0)


def test_latency_per_stage_and_end_to_end() -> None:
    bus, svc = make()
    publish(bus, frame_messages(0, T0))
    svc.tick(T0 + 50 * MS)
    lat = svc.last_state["latency"]
    rows = {r["stage"]: r for r in lat["stages"]}
    assert rows["camera"]["latency"]["last_ms"] == pytest.approx(2.0)
    assert rows["landmarks"]["latency"]["last_ms"] == pytest.approx(21.0)
    assert rows["landmarks"]["added_ms"] == pytest.approx(19.0)
    assert rows["gesture"]["added_ms"] == pytest.approx(3.0)
    assert rows["joint states"]["latency"]["last_ms"] == pytest.approx(40.0)
    assert lat["end_to_end"]["stage"] == "joint states"
    assert lat["end_to_end"]["last_ms"] == pytest.approx(40.0)
    assert lat["robot_camera"]["last_ms"] == pytest.approx(9.0)


def test_a_silent_stage_is_stale_and_leaves_the_end_to_end_figure() -> None:
    bus, svc = make(stale_s=1.0)
    publish(bus, frame_messages(0, T0))
    svc.tick(T0 + 50 * MS)
    # Later frames stop at the gesture stage: pose, modes, gait and bridge went quiet.
    publish(
        bus,
        [s for s in frame_messages(40, T0) if s[0] in (keys.COLOR, keys.LANDMARKS, keys.GESTURE)],
    )
    svc.tick(T0 + 2050 * MS + 50 * MS)
    rows = {r["stage"]: r for r in svc.last_state["latency"]["stages"]}
    assert rows["gesture"]["stale"] is False
    assert rows["joint states"]["stale"] is True
    assert svc.last_state["latency"]["end_to_end"]["stage"] == "gesture"


def test_messages_without_a_capture_stamp_add_no_latency() -> None:
    bus, svc = make()
    publish(bus, [safety(T0)])
    svc.tick(T0 + MS)
    assert svc.latency.report(T0, 2.0)["end_to_end"] is None


def test_health_joins_liveliness_and_reports() -> None:
    bus, svc = make(stale_s=2.0)
    publish(
        bus,
        [
            health("camera", T0),
            health("gesture", T0 - 5 * 10**9),
            health("pose", T0, HealthStatus.DEGRADED),
        ],
    )
    for name in ("camera", "gesture", "pose", "console"):
        bus.declare_token(keys.alive_key("hp1", name))
    svc.poll_alive()
    svc.tick(T0 + 100 * MS)
    rows = {r["service"]: r for r in svc.last_state["services"]}
    assert rows["camera"]["status"] == "ok" and rows["camera"]["alive"] is True
    assert rows["gesture"]["status"] == "silent"  # token up, Health 5 s old
    assert rows["pose"]["status"] == "degraded"
    assert rows["modes"]["status"] == "down" and rows["modes"]["alive"] is False
    assert rows["console"]["alive"] is True  # not in the pipeline list, still shown


def test_estop_goes_out_at_once() -> None:
    bus, svc = make()
    reply = svc.handle_command({"type": "estop", "reason": "test"})
    assert reply["ok"] is True
    [msg] = bus.messages(keys.ESTOP)
    assert msg.reason == "test" and msg.header.source == "console"


@pytest.mark.parametrize(
    "cmd",
    [
        {"type": "reset"},
        {"type": "reset", "confirm": "yes"},
        {"type": "reset", "confirm": 1},
        {"type": "reboot"},
    ],
)
def test_a_reset_is_never_implied(cmd: dict) -> None:
    bus, svc = make()
    assert svc.handle_command(cmd)["ok"] is False
    assert bus.messages(keys.ESTOP_RESET) == []


def test_a_confirmed_reset_goes_out_naming_the_latch() -> None:
    bus, svc = make()
    cmd = {"type": "reset", "confirm": True, "latch_id": "a1b2"}
    assert svc.handle_command(cmd)["ok"] is True
    [msg] = bus.messages(keys.ESTOP_RESET)
    assert msg.confirm is True and msg.latch_id == "a1b2"


def test_a_reset_without_a_latch_id_names_none() -> None:
    bus, svc = make()
    assert svc.handle_command({"type": "reset", "confirm": True})["ok"] is True
    [msg] = bus.messages(keys.ESTOP_RESET)
    assert msg.latch_id == ""  # the bridge clears nothing for it


@pytest.mark.parametrize("latch_id", [7, ["a"], "x" * 65])
def test_a_reset_with_a_malformed_latch_id_is_refused(latch_id: object) -> None:
    bus, svc = make()
    reply = svc.handle_command({"type": "reset", "confirm": True, "latch_id": latch_id})
    assert reply["ok"] is False and "latch_id" in reply["error"]
    assert bus.messages(keys.ESTOP_RESET) == []


def test_state_carries_the_latch_and_why_control_is_blocked() -> None:
    bus, svc = make()
    [mode] = [m for t, m, _ in frame_messages(0, T0) if t is keys.MODE_STATE]
    blocked = mode.model_copy(update={"blocked": "landmarks 9 Hz < 15 Hz"})
    publish(bus, [safety(T0, estopped=True, latch_id="a1b2"), (keys.MODE_STATE, blocked, {})])
    svc.tick(T0 + 40 * MS)
    v = svc.last_state["values"]
    assert v["safety"]["latch_id"] == "a1b2"
    assert v["mode"]["blocked"] == "landmarks 9 Hz < 15 Hz"


def test_hand_frames_are_reencoded_to_jpeg_downscaled() -> None:
    bus, svc = make(max_video_width=320)
    publish(bus, frame_messages(0, T0)[:1])
    svc.tick(T0)
    svc.tick(T0 + 200 * MS)  # no landmarks for it: it goes out after overlay_wait_ms
    img = cv2.imdecode(np.frombuffer(svc.last_frames["hand"], np.uint8), cv2.IMREAD_COLOR)
    assert img is not None
    assert img.shape == (240, 320, 3)
    # Colour survives: the disc in the middle stays orange-ish (BGR: red channel highest).
    b, _g, r = img[120, 160 - 0].astype(int)
    assert r > b


def test_robot_jpeg_passes_through_unchanged() -> None:
    bus, svc = make()
    stages = frame_messages(0, T0)
    publish(bus, stages[1:2])
    svc.tick(T0)
    robot = stages[1][1]
    assert isinstance(robot, ColorFrame) and robot.jpeg is not None
    assert svc.last_frames["robot"] == robot.jpeg.tobytes()


def test_frame_gate_caps_the_rate() -> None:
    gate = FrameGate(fps=12.0)
    frame = ColorFrame(
        header=header("camera", 0, T0),
        camera="hand",
        encoding="bgr8",
        width=640,
        height=480,
        image=hand_image(0),
    )
    # 30 fps input for 3 s, offered at jittery tick times.
    rng = np.random.default_rng(0)
    times = T0 + (np.arange(90) * 33.3e6 + rng.uniform(0, 10e6, 90)).astype(np.int64)
    sent = sum(gate.offer(frame, int(t)) is not None for t in times)
    assert 34 <= sent <= 37  # 12 fps * 3 s, give or take the first and last slot


def test_rates_count_messages_per_second() -> None:
    bus, svc = make()
    period = 50 * MS  # a 20 Hz session
    for i in range(41):
        publish(bus, frame_messages(i, T0, period))
        svc.tick(T0 + i * period + 45 * MS)
    rates = svc.last_state["rates_hz"]
    assert rates["hand/gesture"] == pytest.approx(20.0, abs=1.5)
    assert rates["robot/camera/color"] == pytest.approx(20.0, abs=1.5)
    assert rates["safety/state"] == 0.0


def test_the_enrolment_prompt_reaches_the_page() -> None:
    from hyperpalm_schemas import EnrolPrompt, GestureLabel

    bus, svc = make()
    prompt = EnrolPrompt(
        header=header("enrol", 3, T0),
        profile="ana",
        step=1,
        steps=7,
        label=GestureLabel.TWO,
        instruction="Two: index and middle finger up (a V)",
        state="recording",
        progress=0.5,
        samples=42,
    )
    bus.publish(keys.ENROL, prompt)
    svc.tick(T0 + 20 * MS)
    e = svc.last_state["values"]["enrol"]
    assert (e["profile"], e["step"], e["state"], e["samples"]) == ("ana", 1, "recording", 42)
    assert e["instruction"].startswith("Two")
