"""BNO055 against a fake I2C bus with the chip's register rules, and the bridge publishing its
orientation as robot/body_state (Bosch BNO055 datasheet: CHIP_ID 0xA0; the axis map is
writable in CONFIG mode only; quaternion LSB 2^-14)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hyperpalm_runtime.bus import MemoryBus
from hyperpalm_schemas import keys
from hyperpalm_servo_bridge import imu as bno
from hyperpalm_servo_bridge.drivers.dry_run import DryRunDriver
from hyperpalm_servo_bridge.limits import sit_pose
from hyperpalm_servo_bridge.service import ServoBridgeService
from hyperpalm_servo_bridge.settings import ServoBridgeSettings


class FakeBNO055Bus:
    """Register file of a BNO055 at 0x28 holding ``quaternion`` once in a fusion mode."""

    def __init__(self, chip_id: int = 0xA0) -> None:
        self.regs = [0] * 128
        self.regs[bno.CHIP_ID] = chip_id
        self.regs[bno.OPR_MODE] = bno.MODE_CONFIG
        self.regs[bno.AXIS_MAP_CONFIG], self.regs[bno.AXIS_MAP_SIGN] = 0x24, 0x00
        self.quaternion = (1.0, 0.0, 0.0, 0.0)
        self.fail = False
        self.closed = False

    def write_byte_data(self, i2c_addr: int, register: int, value: int) -> None:
        assert i2c_addr == 0x28 and 0 <= value <= 255
        axis_map = register in (bno.AXIS_MAP_CONFIG, bno.AXIS_MAP_SIGN)
        if axis_map and self.regs[bno.OPR_MODE] != bno.MODE_CONFIG:
            return  # ignored by the chip outside CONFIG mode
        self.regs[register] = value

    def read_byte_data(self, i2c_addr: int, register: int) -> int:
        assert i2c_addr == 0x28
        return self.regs[register]

    def read_i2c_block_data(self, i2c_addr: int, register: int, length: int) -> list[int]:
        assert i2c_addr == 0x28 and register == bno.QUA_DATA_W_LSB and length == 8
        if self.fail:
            raise OSError("[Errno 121] Remote I/O error")
        if self.regs[bno.OPR_MODE] == bno.MODE_CONFIG:
            return [0] * 8  # no fusion output in CONFIG mode
        out: list[int] = []
        for v in self.quaternion:
            raw = round(v * bno.QUATERNION_LSB) & 0xFFFF
            out += [raw & 0xFF, raw >> 8]
        return out

    def close(self) -> None:
        self.closed = True


def rolled(deg: float) -> tuple[float, float, float, float]:
    h = math.radians(deg) / 2
    return (math.cos(h), math.sin(h), 0.0, 0.0)


def test_configure_maps_the_axes_in_config_mode_then_runs_the_imu_fusion() -> None:
    bus = FakeBNO055Bus()
    imu = bno.BNO055(bus, placement="P6", sleep=lambda _s: None)
    imu.configure()
    assert (bus.regs[bno.AXIS_MAP_CONFIG], bus.regs[bno.AXIS_MAP_SIGN]) == (0x21, 0x07)
    assert bus.regs[bno.OPR_MODE] == bno.MODE_IMU


def test_reads_the_fused_quaternion_with_its_sign_and_scale() -> None:
    bus = FakeBNO055Bus()
    imu = bno.BNO055(bus, sleep=lambda _s: None)
    assert imu.quaternion() is None, "nothing before the fusion runs"
    imu.configure()
    bus.quaternion = (0.9, -0.3, 0.2, -0.1)
    q = imu.quaternion()
    assert q is not None
    expected = np.array(bus.quaternion) / np.linalg.norm(bus.quaternion)
    np.testing.assert_allclose(q, expected, atol=2e-4)


def test_refuses_another_chip_and_an_unknown_placement() -> None:
    with pytest.raises(OSError, match="no BNO055"):
        bno.BNO055(FakeBNO055Bus(chip_id=0x00), sleep=lambda _s: None).configure()
    with pytest.raises(ValueError, match="placement"):
        bno.BNO055(FakeBNO055Bus(), placement="P9")


def _bridge(bus_: FakeBNO055Bus) -> ServoBridgeService:
    imu = bno.BNO055(bus_, sleep=lambda _s: None)
    imu.configure()
    driver = DryRunDriver(initial_rad=sit_pose())  # like the hardware drivers: no body pose
    return ServoBridgeService(MemoryBus(), ServoBridgeSettings(), driver=driver, imu=imu)


def test_the_bridge_publishes_the_imu_orientation_and_says_nothing_else_is_measured() -> None:
    fake = FakeBNO055Bus()
    svc = _bridge(fake)
    fake.quaternion = rolled(10.0)
    svc.tick(1_000_000_000)
    state = svc.bus.messages(keys.BODY_STATE)[-1]
    assert state.euler_deg[0] == pytest.approx(10.0, abs=0.05)
    assert not state.velocity_measured and not state.position_measured and not state.fallen
    fake.quaternion = rolled(75.0)
    svc.tick(1_010_000_000)
    assert svc.bus.messages(keys.BODY_STATE)[-1].fallen


def test_a_failing_imu_stops_the_body_state_but_never_the_robot() -> None:
    fake = FakeBNO055Bus()
    svc = _bridge(fake)
    fake.fail = True
    for k in range(50):  # well past max_bus_faults (10) ticks
        svc.tick(1_000_000_000 + k * 10_000_000)
    assert not svc.chain.estopped and svc.chain.driver_faults == 0
    assert svc.imu_faults == 50 and not svc.bus.messages(keys.BODY_STATE)
    assert "imu faults 50" in svc.health()[1]
    svc.close()
    assert fake.closed
