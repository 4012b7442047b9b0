"""Body orientation from a Bosch BNO055 IMU on I2C, for ``robot/body_state`` on hardware.

The servo drivers cannot tell how the body is tilted; the gait's balance feedback needs it.
The BNO055 fuses its accelerometer and gyroscope on the chip (IMU mode: roll and pitch against
gravity, heading relative to power-up, no magnetometer to be upset by the servos' currents)
and reports a unit quaternion, read here in one 8-byte burst.

Registers (Bosch BNO055 datasheet): CHIP_ID 0x00 = 0xA0; OPR_MODE 0x3D (CONFIG 0x00, IMU
0x08; 19 ms to enter CONFIG, 7 ms to leave it); PWR_MODE 0x3E (normal 0x00); PAGE_ID 0x07;
AXIS_MAP_CONFIG 0x41 and AXIS_MAP_SIGN 0x42 (writable in CONFIG; the placements P0-P7 of
section 3.4, P1 the default); QUA_DATA_W_LSB 0x20..0x27 (w, x, y, z, int16 little-endian,
2^14 LSB per unit).

Not Adafruit's adafruit-circuitpython-bno055, for the PCA9685 driver's reason (Blinka's layers
for a few register reads); smbus2 reads the same registers, and tests/test_imu.py checks the
sequence against a fake chip that follows the datasheet.

Bring-up: mount the board, pick the placement whose x points forward and z up, then tilt the
robot by hand and check the signs with ``hyperpalm echo 'hyperpalm/*/robot/body_state'``
(nose down = positive pitch, left side down = negative roll) *before* letting the gait use it.
The gait also switches its balance off by itself if the correction stays saturated (see
hyperpalm_robot.balance), which is what a wrong sign looks like.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from typing import Protocol

log = logging.getLogger("hyperpalm.servo_bridge.imu")

CHIP_ID, PAGE_ID, QUA_DATA_W_LSB = 0x00, 0x07, 0x20
AXIS_MAP_CONFIG, AXIS_MAP_SIGN, OPR_MODE, PWR_MODE = 0x41, 0x42, 0x3D, 0x3E
BNO055_ID, MODE_CONFIG, MODE_IMU, POWER_NORMAL = 0xA0, 0x00, 0x08, 0x00
QUATERNION_LSB = 1 << 14
PLACEMENTS: dict[str, tuple[int, int]] = {
    "P0": (0x21, 0x04),
    "P1": (0x24, 0x00),
    "P2": (0x24, 0x06),
    "P3": (0x21, 0x02),
    "P4": (0x24, 0x03),
    "P5": (0x21, 0x01),
    "P6": (0x21, 0x07),
    "P7": (0x24, 0x05),
}
"""(AXIS_MAP_CONFIG, AXIS_MAP_SIGN) for each mounting placement of the datasheet."""


class ImuBus(Protocol):
    """The subset of ``smbus2.SMBus`` the IMU uses."""

    def write_byte_data(self, i2c_addr: int, register: int, value: int) -> None: ...

    def read_byte_data(self, i2c_addr: int, register: int) -> int: ...

    def read_i2c_block_data(self, i2c_addr: int, register: int, length: int) -> list[int]: ...

    def close(self) -> None: ...


def _int16(lo: int, hi: int) -> int:
    value = lo | (hi << 8)
    return value - 0x10000 if value & 0x8000 else value


class BNO055:
    """One BNO055 in IMU fusion mode."""

    def __init__(
        self,
        bus: ImuBus,
        address: int = 0x28,
        placement: str = "P1",
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        if placement not in PLACEMENTS:
            raise ValueError(f"placement must be one of {sorted(PLACEMENTS)}, not {placement!r}")
        self.bus, self.address, self.placement = bus, address, placement
        self._sleep = sleep

    def configure(self) -> None:
        """Check the chip, map the axes, and start the IMU fusion."""
        b, a = self.bus, self.address
        chip = b.read_byte_data(a, CHIP_ID)
        if chip != BNO055_ID:
            raise OSError(f"no BNO055 at 0x{a:02x} (chip id 0x{chip:02x}, expected 0xa0)")
        b.write_byte_data(a, PAGE_ID, 0)
        b.write_byte_data(a, OPR_MODE, MODE_CONFIG)
        self._sleep(0.025)
        b.write_byte_data(a, PWR_MODE, POWER_NORMAL)
        config, sign = PLACEMENTS[self.placement]
        b.write_byte_data(a, AXIS_MAP_CONFIG, config)
        b.write_byte_data(a, AXIS_MAP_SIGN, sign)
        b.write_byte_data(a, OPR_MODE, MODE_IMU)
        self._sleep(0.01)

    def quaternion(self) -> tuple[float, float, float, float] | None:
        """The fused orientation (w, x, y, z), normalised; None before the fusion has one."""
        raw = self.bus.read_i2c_block_data(self.address, QUA_DATA_W_LSB, 8)
        w, x, y, z = (_int16(raw[i], raw[i + 1]) / QUATERNION_LSB for i in range(0, 8, 2))
        norm = (w * w + x * x + y * y + z * z) ** 0.5
        if norm < 0.5:  # all zeros until the first fusion output
            return None
        return (w / norm, x / norm, y / norm, z / norm)

    def close(self) -> None:
        self.bus.close()


def open_bno055(i2c_bus: int, address: int, placement: str) -> BNO055:
    """A configured BNO055 on /dev/i2c-<i2c_bus> (needs smbus2, the ``hardware`` extra)."""
    from smbus2 import SMBus

    imu = BNO055(SMBus(i2c_bus), address, placement)
    imu.configure()
    log.info("BNO055 at 0x%02x on i2c-%d, placement %s", address, i2c_bus, placement)
    return imu
