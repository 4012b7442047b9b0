"""Feetech SCS/STS packets, byte for byte, and the driver over a pseudo-terminal.

Reference frames are the worked examples in the Feetech SCS/STS communication protocol
manual (FT-SCS-Protocol, "Instruction packet" examples): PING ID 1 = FF FF 01 02 01 FB;
READ present position (0x38, 2 bytes) of ID 1 = FF FF 01 04 02 38 02 BE, answered by
FF FF 01 04 00 18 05 DD (position 0x0518 = 1304, little-endian STS); WRITE goal position
2048 to ID 1 = FF FF 01 05 03 2A 00 08 C4.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import pytest

from hyperpalm_servo_bridge.calibration import default_calibration
from hyperpalm_servo_bridge.drivers import feetech as ft
from hyperpalm_servo_bridge.drivers.serial_link import BusError, BusTimeout, CorruptReply

H = bytes.fromhex


def status(servo_id: int, params: bytes, error: int = 0) -> bytes:
    body = bytes((servo_id, len(params) + 2, error)) + params
    return b"\xff\xff" + body + bytes((ft.checksum(body),))


def test_packets_match_the_manual_examples() -> None:
    assert ft.packet(1, ft.PING) == H("ff ff 01 02 01 fb")
    assert ft.read_packet(1, ft.ADDR_PRESENT_POSITION, 2) == H("ff ff 01 04 02 38 02 be")
    assert ft.write_packet(1, ft.ADDR_GOAL_POSITION, ft.encode_word(2048, "sts")) == H(
        "ff ff 01 05 03 2a 00 08 c4"
    )
    reply = ft.parse_status(H("ff ff 01 04 00 18 05 dd"))
    assert (reply.servo_id, reply.error, ft.decode_word(reply.params, "sts")) == (1, 0, 1304)


def test_sync_write_layout_and_checksum() -> None:
    pkt = ft.sync_write_packet(ft.ADDR_GOAL_POSITION, [(1, H("00 08")), (2, H("ff 0f"))])
    # FF FF FE LEN=2+2+2*3 0x83 addr=0x2A size=2 | id data.. | checksum
    assert pkt[:7] == H("ff ff fe 0a 83 2a 02")
    assert pkt[7:13] == H("01 00 08 02 ff 0f")
    assert pkt[-1] == (~sum(pkt[2:-1])) & 0xFF
    with pytest.raises(ValueError):
        ft.sync_write_packet(0x2A, [(1, b"\x00"), (2, b"\x00\x00")])


def test_word_encodings() -> None:
    assert ft.encode_word(-5, "sts") == H("05 80")  # bit 15 is the sign on STS
    assert ft.decode_word(H("05 80"), "sts") == -5
    assert ft.encode_word(0x0123, "scs") == H("01 23")  # SCS is big-endian
    assert ft.decode_word(H("01 23"), "scs") == 0x0123


@pytest.mark.parametrize(
    "frame",
    [
        H("ff ff 01 04 00 18 05 de"),  # checksum off by one
        H("ff ff 01 05 00 18 05 dd"),  # length disagrees with the frame
        H("fe ff 01 04 00 18 05 dd"),  # not a header
    ],
)
def test_corrupt_status_frames_are_refused(frame: bytes) -> None:
    with pytest.raises(CorruptReply):
        ft.parse_status(frame)


def test_read_over_pty_skips_noise(pty_servo: Any, serial_link: Any) -> None:
    pty_servo.replies[H("ff ff 01 04 02 38 02 be")] = H("00 13 ff ff 01 04 00 18 05 dd")
    bus = ft.FeetechBus(serial_link(pty_servo.port), "sts", timeout_s=0.5)
    assert bus.read(1, ft.ADDR_PRESENT_POSITION, 2) == H("18 05")


def test_timeout_when_the_servo_is_silent(pty_servo: Any, serial_link: Any) -> None:
    bus = ft.FeetechBus(serial_link(pty_servo.port), "sts", timeout_s=0.05)
    t0 = time.monotonic()
    with pytest.raises(BusTimeout):
        bus.read(1, ft.ADDR_PRESENT_POSITION, 2)
    assert time.monotonic() - t0 < 10.0  # bounded, not hung (50 ms set; a loaded machine)


def test_corrupt_reply_and_servo_error_over_pty(pty_servo: Any, serial_link: Any) -> None:
    bus = ft.FeetechBus(serial_link(pty_servo.port), "sts", timeout_s=0.5)
    pty_servo.replies[ft.read_packet(1, 0x38, 2)] = H("ff ff 01 04 00 18 05 00")
    with pytest.raises(CorruptReply):
        bus.read(1, 0x38, 2)
    pty_servo.replies[ft.read_packet(1, 0x38, 2)] = status(1, H("18 05"), error=0x20)
    with pytest.raises(BusError, match="error 0x20"):
        bus.read(1, 0x38, 2)
    pty_servo.replies[ft.read_packet(1, 0x38, 2)] = status(7, H("18 05"))
    with pytest.raises(CorruptReply, match="expected 1"):
        bus.read(1, 0x38, 2)


def test_driver_sync_writes_and_reads_back_through_calibration(
    pty_servo: Any, serial_link: Any
) -> None:
    cal = default_calibration("feetech")
    ids = [j.servo_id for j in cal.joints]
    ticks = [2048 + 10 * i for i in range(12)]
    pty_servo.replies[ft.sync_read_packet(ft.ADDR_PRESENT_POSITION, 2, ids)] = b"".join(
        status(i, t.to_bytes(2, "little")) for i, t in zip(ids, ticks, strict=True)
    )
    driver = ft.FeetechDriver(cal, timeout_s=0.5, link=serial_link(pty_servo.port))
    driver.open()
    q = driver.read_positions()
    assert q is not None
    np.testing.assert_allclose(q, (np.array(ticks) - 2048) / (4096 / (2 * np.pi)))

    pty_servo.received.clear()
    driver.write_positions(q)
    driver.set_torque(True)
    deadline = time.monotonic() + 1.0
    goal = ft.sync_write_packet(
        ft.ADDR_GOAL_POSITION,
        [(i, t.to_bytes(2, "little")) for i, t in zip(ids, ticks, strict=True)],
    )
    torque = ft.sync_write_packet(ft.ADDR_TORQUE_ENABLE, [(i, b"\x01") for i in ids])
    while bytes(pty_servo.received) != goal + torque and time.monotonic() < deadline:
        time.sleep(0.01)
    assert bytes(pty_servo.received) == goal + torque
    driver.close()
    off = ft.sync_write_packet(ft.ADDR_TORQUE_ENABLE, [(i, b"\x00") for i in ids])
    assert pty_servo.wait_for(lambda got: got.endswith(off)).endswith(off)


def test_driver_refuses_nan() -> None:
    driver = ft.FeetechDriver(default_calibration("feetech"), link=None)
    driver.bus = ft.FeetechBus(
        link=None, series="sts"
    )  # no bytes are sent: to_units refuses NaN first
    with pytest.raises(ValueError):
        driver.write_positions(np.full(12, np.nan))


def test_scs_series_reads_each_servo_big_endian(pty_servo: Any, serial_link: Any) -> None:
    ids = [1, 2, 3]
    for i in ids:  # SCS has no sync read: one READ per servo, words big-endian
        pty_servo.replies[ft.read_packet(i, ft.ADDR_PRESENT_POSITION, 2)] = status(
            i, (500 + i).to_bytes(2, "big")
        )
    bus = ft.FeetechBus(serial_link(pty_servo.port), "scs", timeout_s=0.5)
    assert bus.read_positions(ids) == [501, 502, 503]
    pty_servo.received.clear()
    bus.write_positions(ids, [100, 200, 300])
    want = ft.sync_write_packet(
        ft.ADDR_GOAL_POSITION, [(1, H("00 64")), (2, H("00 c8")), (3, H("01 2c"))]
    )
    assert pty_servo.wait_for(lambda got: got == want) == want


class CapturePort:
    """What feetech-servo-sdk's packet handler writes, without a serial port."""

    is_using = False
    sent = b""

    def clearPort(self) -> None:
        pass

    def writePort(self, packet: list[int]) -> int:
        self.sent = bytes(packet)
        self.is_using = False  # tx-only calls leave the port claimed for the reply
        return len(packet)

    def setPacketTimeout(self, length: int) -> None:
        pass


@pytest.mark.parametrize(("series", "end"), [("sts", 0), ("scs", 1)])
def test_matches_the_feetech_sdk_byte_for_byte(series: ft.Series, end: int) -> None:
    # feetech-servo-sdk (scservo_sdk, the one LeRobot drives its Feetech arms with) is installed
    # with the dev tools; its byte order is a module-wide switch (0 little-endian STS, 1 SCS).
    sdk = pytest.importorskip("scservo_sdk")
    port = CapturePort()
    handler = sdk.PacketHandler(end)
    try:
        for servo_id, value in ((1, 2048), (7, 0), (12, 4095), (3, 1304)):
            word = sdk.SCS_TOSCS(value, 15) if series == "sts" else value
            handler.write2ByteTxOnly(port, servo_id, ft.ADDR_GOAL_POSITION, word)
            ours = ft.write_packet(servo_id, ft.ADDR_GOAL_POSITION, ft.encode_word(value, series))
            assert port.sent == ours, (servo_id, value)
            handler.readTx(port, servo_id, ft.ADDR_PRESENT_POSITION, 2)
            assert port.sent == ft.read_packet(servo_id, ft.ADDR_PRESENT_POSITION, 2)
        handler.write1ByteTxOnly(port, 5, ft.ADDR_TORQUE_ENABLE, 1)
        assert port.sent == ft.write_packet(5, ft.ADDR_TORQUE_ENABLE, b"\x01")
        if series == "sts":  # sign-magnitude words, both ways
            for value in (-1, -2048, 300):
                raw = ft.encode_word(value, "sts")
                assert raw == bytes((sdk.SCS_LOBYTE(sdk.SCS_TOSCS(value, 15)),
                                     sdk.SCS_HIBYTE(sdk.SCS_TOSCS(value, 15))))  # fmt: skip
                assert ft.decode_word(raw, "sts") == sdk.SCS_TOHOST(
                    sdk.SCS_MAKEWORD(raw[0], raw[1]), 15
                )
        items = [(i, ft.encode_word(100 * i, series)) for i in (1, 2, 3, 12)]
        group = sdk.GroupSyncWrite(port, handler, ft.ADDR_GOAL_POSITION, 2)
        for i, data in items:
            assert group.addParam(i, list(data))
        group.txPacket()
        assert port.sent == ft.sync_write_packet(ft.ADDR_GOAL_POSITION, items)
        reader = sdk.GroupSyncRead(port, handler, ft.ADDR_PRESENT_POSITION, 2)
        for i in (1, 2, 3, 12):
            assert reader.addParam(i)
        reader.txPacket()
        assert port.sent == ft.sync_read_packet(ft.ADDR_PRESENT_POSITION, 2, [1, 2, 3, 12])
    finally:
        sdk.SCS_SETEND(0)
