"""Feetech SCS/STS serial bus servos: the packet layer and a 12-joint driver.

Packet: FF FF ID LEN INSTR PARAMS... CHECKSUM, LEN = len(PARAMS) + 2,
CHECKSUM = ~(ID + LEN + INSTR + sum(PARAMS)) & 0xFF. Replies carry an error byte in
place of INSTR. STS servos store words little-endian with bit 15 as the sign; SCS big-endian.
Addresses (SMS/STS memory table): torque enable 0x28, goal position 0x2A, present position 0x38.

The packet layer is our own, not feetech-servo-sdk's (``scservo_sdk``, the one LeRobot uses):
that SDK keeps the byte order in a module-wide global (``SCS_SETEND``, so STS and SCS cannot be
told apart per bus) and owns the serial port through its ``PortHandler``, while the bridge's bus
drivers share one serial layer with deadlines and resync on noise (serial_link.py, bus_driver.py)
that the fault tests drive over pseudo-terminals. The frames are the same: tests/test_feetech.py
compares ours with the SDK's byte for byte for STS and SCS (read, write, sync read, sync write).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

from hyperpalm_servo_bridge.calibration import RobotCalibration
from hyperpalm_servo_bridge.drivers.base import register
from hyperpalm_servo_bridge.drivers.bus_driver import PacketBus, SerialBusDriver, StatusReply
from hyperpalm_servo_bridge.drivers.serial_link import (
    BusError,
    ByteLink,
    CorruptReply,
    read_exact,
    sync_to,
)

log = logging.getLogger("hyperpalm.servo_bridge.feetech")

HEADER = b"\xff\xff"
BROADCAST_ID = 0xFE
PING, READ, WRITE, SYNC_READ, SYNC_WRITE = 0x01, 0x02, 0x03, 0x82, 0x83
ADDR_TORQUE_ENABLE = 0x28
ADDR_GOAL_POSITION = 0x2A
ADDR_PRESENT_POSITION = 0x38
Series = Literal["sts", "scs"]


def checksum(body: bytes) -> int:
    """Feetech checksum over ID, LEN, INSTR/ERROR and params."""
    return (~sum(body)) & 0xFF


def packet(servo_id: int, instruction: int, params: bytes = b"") -> bytes:
    if not 0 <= servo_id <= 0xFE:
        raise ValueError(f"servo id {servo_id} out of range")
    if len(params) > 250:
        raise ValueError("packet too long")
    body = bytes((servo_id, len(params) + 2, instruction)) + params
    return HEADER + body + bytes((checksum(body),))


def read_packet(servo_id: int, address: int, length: int) -> bytes:
    return packet(servo_id, READ, bytes((address, length)))


def write_packet(servo_id: int, address: int, data: bytes) -> bytes:
    return packet(servo_id, WRITE, bytes((address,)) + data)


def sync_write_packet(address: int, items: Sequence[tuple[int, bytes]]) -> bytes:
    """One broadcast packet writing the same-length ``data`` at ``address`` on many servos."""
    if not items:
        raise ValueError("sync write needs at least one servo")
    size = len(items[0][1])
    if any(len(d) != size for _, d in items):
        raise ValueError("sync write data must all be the same length")
    params = bytes((address, size)) + b"".join(bytes((i,)) + d for i, d in items)
    return packet(BROADCAST_ID, SYNC_WRITE, params)


def sync_read_packet(address: int, length: int, ids: Sequence[int]) -> bytes:
    """STS only: every listed servo answers with its own status packet, in order."""
    return packet(BROADCAST_ID, SYNC_READ, bytes((address, length, *ids)))


def encode_word(value: int, series: Series) -> bytes:
    """A position word: STS is sign-magnitude little-endian, SCS plain big-endian."""
    if series == "sts":
        raw = (abs(value) & 0x7FFF) | (0x8000 if value < 0 else 0)
        return raw.to_bytes(2, "little")
    if not 0 <= value <= 0xFFFF:
        raise ValueError(f"SCS word {value} out of range")
    return value.to_bytes(2, "big")


def decode_word(data: bytes, series: Series) -> int:
    if series == "sts":
        raw = int.from_bytes(data[:2], "little")
        return -(raw & 0x7FFF) if raw & 0x8000 else raw
    return int.from_bytes(data[:2], "big")


@dataclass(frozen=True)
class Status:
    servo_id: int
    error: int
    params: bytes


def parse_status(frame: bytes) -> Status:
    """Check and split one complete status frame (header included)."""
    if len(frame) < 6 or frame[:2] != HEADER:
        raise CorruptReply(f"bad status frame {frame.hex(' ')}")
    length = frame[3]
    if length < 2 or len(frame) != length + 4:
        raise CorruptReply(f"status length {length} does not match {len(frame)} bytes")
    if checksum(frame[2:-1]) != frame[-1]:
        raise CorruptReply(f"checksum mismatch in {frame.hex(' ')}")
    return Status(frame[2], frame[4], frame[5:-1])


def read_status(link: ByteLink, deadline: float) -> Status:
    sync_to(link, HEADER, deadline)
    head = read_exact(link, 2, deadline)
    if head[0] == 0xFF:  # a third 0xFF: the header was padded; shift by one
        head = head[1:] + read_exact(link, 1, deadline)
    if head[1] < 2:
        raise CorruptReply(f"status length {head[1]} too short")
    rest = read_exact(link, head[1], deadline)
    return parse_status(HEADER + head + rest)


class FeetechBus(PacketBus):
    """Transactions on one half-duplex Feetech bus."""

    def __init__(self, link: ByteLink, series: Series = "sts", timeout_s: float = 0.02) -> None:
        super().__init__(link, timeout_s)
        self.series = series

    def read_packet(self, servo_id: int, address: int, length: int) -> bytes:
        return read_packet(servo_id, address, length)

    def sync_read_packet(self, address: int, length: int, ids: Sequence[int]) -> bytes:
        return sync_read_packet(address, length, ids)

    def sync_write_packet(self, address: int, items: Sequence[tuple[int, bytes]]) -> bytes:
        return sync_write_packet(address, items)

    def read_status(self, deadline: float) -> Status:
        return read_status(self.link, deadline)

    def check_error(self, status: StatusReply) -> None:
        if status.error:
            raise BusError(f"servo {status.servo_id} reports error 0x{status.error:02x}")

    def read_positions(self, ids: Sequence[int]) -> list[int]:
        if self.series == "sts":
            words = self.sync_read(ids, ADDR_PRESENT_POSITION, 2)
        else:  # SCS has no sync read
            words = [self.read(i, ADDR_PRESENT_POSITION, 2) for i in ids]
        return [decode_word(w, self.series) for w in words]

    def write_positions(self, ids: Sequence[int], ticks: Sequence[int]) -> None:
        items = [(i, encode_word(t, self.series)) for i, t in zip(ids, ticks, strict=True)]
        self.sync_write(ADDR_GOAL_POSITION, items)

    def set_torque(self, ids: Sequence[int], enabled: bool) -> None:
        self.sync_write(ADDR_TORQUE_ENABLE, [(i, bytes((int(enabled),))) for i in ids])


@register("feetech")
class FeetechDriver(SerialBusDriver):
    """Twelve Feetech servos on one bus, one sync write per command."""

    name = "feetech"

    def __init__(
        self,
        calibration: RobotCalibration,
        port: str = "/dev/ttyUSB0",
        baudrate: int = 1_000_000,
        series: Series = "sts",
        timeout_s: float = 0.02,
        link: ByteLink | None = None,
    ) -> None:
        super().__init__(calibration, port, baudrate, timeout_s, link)
        self.series = series

    def make_bus(self, link: ByteLink) -> FeetechBus:
        return FeetechBus(link, self.series, self.timeout_s)
