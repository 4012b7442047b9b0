"""PCA9685 16-channel PWM board over I2C, driving hobby servos at 50 Hz.

Registers (NXP datasheet): MODE1 0x00 (RESTART 0x80, AI 0x20, SLEEP 0x10), MODE2 0x01
(OUTDRV 0x04), LEDn_ON_L = 0x06 + 4n, then ON_H, OFF_L, OFF_H (bit 4 of *_H = full on/off),
ALL_LED_OFF_H 0xFD, PRE_SCALE 0xFE = round(osc / (4096 * f)) - 1, writable only asleep.
Hobby servos cannot report position, so ``read_positions`` returns None.

Not Adafruit's adafruit-circuitpython-pca9685: it reaches the bus through Blinka (Adafruit-Blinka
with its platform detection, busio and board layers, pyftdi, binho-host-adapter and sysv_ipc, a
C extension, on Linux) for
what is a handful of register writes, and it takes pulse widths as 16-bit duty cycles rather
than the calibration's microseconds. smbus2 talks to /dev/i2c-N directly. The register
sequence is the datasheet's, as Adafruit's is (sleep, PRE_SCALE = round(osc / (4096 f)) - 1,
wake, then RESTART | AI); tests/test_pca9685.py checks it byte for byte against a fake bus that
enforces the datasheet's rules, and the datasheet's own PRE_SCALE example.
"""

from __future__ import annotations

import logging
import time
from typing import Protocol

import numpy as np

from hyperpalm_servo_bridge.calibration import RobotCalibration
from hyperpalm_servo_bridge.drivers.base import ServoDriver, register

log = logging.getLogger("hyperpalm.servo_bridge.pca9685")

MODE1, MODE2, LED0_ON_L, ALL_LED_ON_L, ALL_LED_OFF_H, PRE_SCALE = 0x00, 0x01, 0x06, 0xFA, 0xFD, 0xFE
RESTART, AI, SLEEP, ALLCALL = 0x80, 0x20, 0x10, 0x01
OUTDRV = 0x04
FULL = 0x10
OSC_HZ = 25_000_000


class I2CBus(Protocol):
    """The subset of ``smbus2.SMBus`` this driver uses."""

    def write_byte_data(self, i2c_addr: int, register: int, value: int) -> None: ...

    def read_byte_data(self, i2c_addr: int, register: int) -> int: ...

    def write_i2c_block_data(self, i2c_addr: int, register: int, data: list[int]) -> None: ...

    def close(self) -> None: ...


def prescale_for(frequency_hz: float, oscillator_hz: float = OSC_HZ) -> int:
    value = round(oscillator_hz / (4096.0 * frequency_hz)) - 1
    if not 3 <= value <= 255:
        raise ValueError(f"{frequency_hz} Hz needs prescale {value}, outside 3-255")
    return value


class PCA9685:
    """Register-level access to one board."""

    def __init__(self, bus: I2CBus, address: int = 0x40, oscillator_hz: float = OSC_HZ) -> None:
        self.bus, self.address, self.oscillator_hz = bus, address, oscillator_hz
        self.frequency_hz = 0.0

    def configure(self, frequency_hz: float) -> None:
        """All outputs off, set the frequency, wake with auto-increment and totem-pole outputs."""
        self.all_off()
        prescale = prescale_for(frequency_hz, self.oscillator_hz)
        mode1 = self.bus.read_byte_data(self.address, MODE1)
        self.bus.write_byte_data(self.address, MODE1, (mode1 & ~RESTART & 0xFF) | SLEEP)
        self.bus.write_byte_data(self.address, PRE_SCALE, prescale)
        self.bus.write_byte_data(self.address, MODE2, OUTDRV)
        self.bus.write_byte_data(self.address, MODE1, (mode1 & ~SLEEP & ~RESTART & 0xFF) | AI)
        time.sleep(0.0005)  # datasheet: the oscillator needs 500 µs after SLEEP clears
        self.bus.write_byte_data(self.address, MODE1, (mode1 & ~SLEEP & 0xFF) | AI | RESTART)
        # The real period follows the rounded prescale, so pulse widths use it, not the request.
        self.frequency_hz = self.oscillator_hz / (4096.0 * (prescale + 1))

    def set_counts(self, channel: int, on: int, off: int) -> None:
        if not 0 <= channel <= 15 or not 0 <= on <= 4095 or not 0 <= off <= 4095:
            raise ValueError(f"bad PWM channel {channel} or counts {on}, {off}")
        data = [on & 0xFF, on >> 8, off & 0xFF, off >> 8]
        self.bus.write_i2c_block_data(self.address, LED0_ON_L + 4 * channel, data)

    def counts_for(self, pulse_us: float) -> int:
        if self.frequency_hz <= 0:
            raise RuntimeError("configure() first")
        return round(pulse_us * 1e-6 * self.frequency_hz * 4096.0)

    def set_pulse_us(self, channel: int, pulse_us: float) -> None:
        self.set_counts(channel, 0, self.counts_for(pulse_us))

    def channel_off(self, channel: int) -> None:
        self.bus.write_i2c_block_data(self.address, LED0_ON_L + 4 * channel, [0, 0, 0, FULL])

    def all_off(self) -> None:
        """Full-off on every channel: servos stop receiving pulses and go limp."""
        self.bus.write_byte_data(self.address, ALL_LED_OFF_H, FULL)


@register("pca9685")
class Pca9685Driver(ServoDriver):
    """Twelve hobby servos on PCA9685 channels; pulses from the calibration."""

    name = "pca9685"

    def __init__(
        self,
        calibration: RobotCalibration,
        i2c_bus: int = 1,
        address: int = 0x40,
        frequency_hz: float = 50.0,
        oscillator_hz: float = OSC_HZ,
        bus: I2CBus | None = None,
    ) -> None:
        if calibration.kind != "pwm":
            raise ValueError("the PCA9685 driver needs a 'pwm' calibration (pulse widths in µs)")
        self.calibration = calibration
        self.i2c_bus, self.address, self.frequency_hz = i2c_bus, address, frequency_hz
        self.oscillator_hz = oscillator_hz
        self._bus = bus
        self.board: PCA9685 | None = None
        self.channels = [j.servo_id for j in calibration.joints]
        self.torque = False

    def open(self) -> None:
        bus = self._bus
        if bus is None:
            from smbus2 import SMBus

            bus = SMBus(self.i2c_bus)
        self.board = PCA9685(bus, self.address, self.oscillator_hz)
        self.board.configure(self.frequency_hz)
        self.torque = False

    def _board(self) -> PCA9685:
        if self.board is None:
            raise RuntimeError("driver not open")
        return self.board

    def read_positions(self) -> np.ndarray | None:
        return None

    def write_positions(self, positions_rad: np.ndarray) -> None:
        board = self._board()
        pulses = self.calibration.to_units(positions_rad)  # refuses NaN, clamps to servo range
        if not self.torque:
            return  # torque off means no pulses; a write must not re-energise the servos
        for channel, pulse in zip(self.channels, pulses, strict=True):
            board.set_pulse_us(channel, float(pulse))

    def set_torque(self, enabled: bool) -> None:
        board = self._board()
        if not enabled:
            board.all_off()
        self.torque = enabled

    def close(self) -> None:
        if self.board is None:
            return
        try:
            self.board.all_off()
        except OSError as exc:
            log.error("PWM off at close failed: %s", exc)
        finally:
            self.board.bus.close()
            self.board = None
