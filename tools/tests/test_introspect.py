"""``hyperpalm list / hz / bw``: the statistics, and the commands against a live publisher."""

from __future__ import annotations

import re
import subprocess
import sys
import threading

import pytest

from hyperpalm_runtime.testing import loopback_router, peer_env, peer_settings, wait_for
from hyperpalm_runtime.zenoh_bus import ZenohBus
from hyperpalm_schemas import EStop, Header, encode
from hyperpalm_tools.introspect import Census, KeyStats


def test_rate_and_bandwidth_over_the_window() -> None:
    s = KeyStats(window=11)
    for i in range(21):  # 20 Hz, 100 B each; the window keeps the last 11
        s.add(i * 50_000_000, 100)
    assert s.rate_hz() == pytest.approx(20.0)
    assert s.bandwidth_bps() == pytest.approx(2000.0)
    assert "average rate: 20.000" in s.hz_line()
    assert "2.00 KB/s from 11 messages" in s.bw_line()


def test_census_names_type_and_publisher() -> None:
    now = [0]
    c = Census(lambda: now[0])
    msg = encode(EStop(header=Header(source="console", seq=0, stamp_ns=1), reason="x"))
    for i in range(5):
        now[0] = i * 100_000_000
        c.on_message("hyperpalm/hp1/safety/estop", msg)
    c.on_message("hyperpalm/hp1/junk", b"not a message")
    table = c.table()
    row = next(r for r in table if "safety/estop" in r)
    assert "EStop" in row and "console" in row and "10.0Hz" in row
    assert "malformed" in next(r for r in table if "junk" in r)


@pytest.mark.integration
def test_list_hz_and_bw_commands_see_a_live_publisher() -> None:
    with loopback_router() as endpoint:
        env = peer_env(endpoint)
        bus = ZenohBus(peer_settings(endpoint))
        key = "hyperpalm/hp1/safety/estop"
        stop = threading.Event()

        def publish() -> None:
            seq = 0
            while not stop.wait(0.05):
                msg = EStop(header=Header(source="tester", seq=seq, stamp_ns=1), reason="r" * 50)
                bus.put_raw(key, encode(msg))
                seq += 1

        t = threading.Thread(target=publish, daemon=True)
        t.start()
        try:
            hp = [sys.executable, "-m", "hyperpalm_tools"]

            def run(*args: str) -> str:
                out = subprocess.run([*hp, *args], env=env, capture_output=True, text=True,
                                     timeout=60)  # fmt: skip
                assert out.returncode == 0, out.stderr
                return out.stdout

            listed = run("list", "--duration", "4")
            row = next(r for r in listed.splitlines() if "safety/estop" in r)
            assert "EStop" in row and "tester" in row
            hz = float(re.findall(r"([\d.]+)Hz", row)[0])
            assert 2.0 < hz < 40.0  # 20 Hz sent; a loaded machine bunches them
            rates = re.findall(r"average rate: ([\d.]+)", run("hz", key, "--duration", "4"))
            assert rates and 2.0 < float(rates[-1]) < 40.0
            bw = run("bw", key, "--duration", "4")
            assert "B/s from" in bw and "Message size mean" in bw
        finally:
            stop.set()
            t.join(2.0)
            bus.close()


@pytest.mark.integration
def test_foxglove_live_view_advertises_the_channels_and_sends_images() -> None:
    import asyncio
    import json
    import socket

    import numpy as np
    import websockets
    from websockets.typing import Subprotocol

    from hyperpalm_schemas import ColorFrame

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with loopback_router() as endpoint:
        env = peer_env(endpoint)
        bus = ZenohBus(peer_settings(endpoint))
        live = subprocess.Popen(
            [sys.executable, "-m", "hyperpalm_tools", "foxglove", "--port", str(port),
             "--duration", "60"],
            env=env, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        try:
            key = "hyperpalm/hp1/camera/color"
            assert wait_for(lambda: bus.has_subscribers(key), 30)
            image = np.zeros((48, 64, 3), np.uint8)

            def frame(seq: int) -> bytes:
                h = Header(source="camera", seq=seq, stamp_ns=seq + 1)
                return encode(ColorFrame(header=h, camera="demo", encoding="bgr8", width=64,
                                         height=48, image=image))  # fmt: skip

            async def client() -> tuple[set[str], int]:
                uri = f"ws://127.0.0.1:{port}"
                async with websockets.connect(
                    uri,
                    subprotocols=[
                        Subprotocol("foxglove.sdk.v1"),
                        Subprotocol("foxglove.websocket.v1"),
                    ],
                ) as ws:
                    topics: dict[int, str] = {}
                    for _ in range(20):
                        msg = json.loads(await asyncio.wait_for(ws.recv(), 10))
                        if msg.get("op") == "advertise":
                            topics.update({c["id"]: c["topic"] for c in msg["channels"]})
                        # each channel may come in an advertise of its own, in any order
                        if {"/hand_camera/image", "/robot_description"} <= set(topics.values()):
                            break
                    cid = next(i for i, t in topics.items() if t == "/hand_camera/image")
                    sub = {"op": "subscribe", "subscriptions": [{"id": 1, "channelId": cid}]}
                    await ws.send(json.dumps(sub))
                    for seq in range(50):
                        bus.put_raw(key, frame(seq))
                        await asyncio.sleep(0.1)
                        try:
                            data = await asyncio.wait_for(ws.recv(), 0.05)
                        except TimeoutError:
                            continue
                        if isinstance(data, bytes) and data[0] == 1:  # a message data frame
                            return set(topics.values()), len(data)
                    return set(topics.values()), 0

            # the image channel is advertised once the first frame has come through
            for seq in range(10):
                bus.put_raw(key, frame(seq))
            topics, size = asyncio.run(client())
            assert "/hand_camera/image" in topics and "/robot_description" in topics
            assert size > 100
        finally:
            live.terminate()
            live.wait(30)
            bus.close()
