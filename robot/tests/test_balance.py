"""Body-attitude feedback: the legs push a tilted body back, and the feet step under a drift."""

from __future__ import annotations

import numpy as np
import pytest

from hyperpalm_robot.balance import Balance, BalanceGains, Measured, measured_from

MS = 1_000_000


def measured(
    roll: float = 0.0, pitch: float = 0.0, vx: float = 0.0, vy: float = 0.0, t_ms: int = 0
) -> Measured:
    return Measured(np.array([roll, pitch]), np.array([vx, vy]), t_ms * MS)


def test_a_body_tilted_past_the_command_is_tilted_back() -> None:
    b = Balance()
    b.update(measured(roll=0.05, pitch=-0.03), desired_tilt=np.zeros(2), walked=np.zeros(2))
    assert b.tilt_correction[0] < 0.0 < b.tilt_correction[1]
    on_target = Balance()
    on_target.update(measured(roll=0.1), desired_tilt=np.array([0.1, 0.0]), walked=np.zeros(2))
    np.testing.assert_allclose(on_target.tilt_correction, 0.0, atol=1e-12)


def test_corrections_are_capped() -> None:
    gains = BalanceGains()
    b = Balance(gains)
    b.update(measured(roll=1.0, pitch=-1.0, vx=2.0, vy=-2.0), np.zeros(2), np.zeros(2))
    assert np.all(np.abs(b.tilt_correction) <= gains.tilt_limit_rad + 1e-12)
    assert np.all(np.abs(b.placement) <= gains.placement_limit_m + 1e-12)


def test_a_drifting_body_is_caught_by_stepping_into_the_drift() -> None:
    b = Balance()
    b.update(measured(vx=0.25, vy=-0.1), np.zeros(2), walked=np.array([0.2, 0.0]))
    assert b.placement[0] > 0.0 > b.placement[1]
    b.update(measured(vx=0.2, t_ms=10), np.zeros(2), walked=np.array([0.2, 0.0]))
    np.testing.assert_allclose(b.placement, 0.0, atol=1e-12)


def test_velocity_is_turned_into_the_body_frame() -> None:
    m = measured_from((0.0, 0.0, 90.0), (0.0, 0.3, 0.0), stamp_ns=1)
    assert m.velocity_mps is not None
    np.testing.assert_allclose(m.velocity_mps, np.array([0.3, 0.0]), atol=1e-12)
    m = measured_from((10.0, -5.0, 0.0), (0.1, 0.0, 0.0), stamp_ns=1)
    np.testing.assert_allclose(m.tilt_rad, np.radians([10.0, -5.0]))


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_measurements_give_finite_corrections(bad: float) -> None:
    b = Balance()
    b.update(measured(roll=bad, vx=bad), np.zeros(2), np.zeros(2))
    assert np.all(np.isfinite(b.tilt_correction)) and np.all(np.isfinite(b.placement))


def test_without_a_measured_velocity_only_the_tilt_is_corrected() -> None:
    b = Balance()
    imu_only = Measured(np.array([0.05, 0.0]), None, 0)
    b.update(imu_only, np.zeros(2), walked=np.array([0.2, 0.0]))
    assert b.tilt_correction[0] < 0.0
    np.testing.assert_array_equal(b.placement, 0.0)
    assert measured_from((5.0, 0.0, 30.0), None, 1).velocity_mps is None


def test_a_correction_stuck_at_its_cap_for_a_second_switches_the_feedback_off() -> None:
    gains = BalanceGains()
    b = Balance(gains)
    tilted = measured(roll=0.4)  # far past what the capped correction can level
    for i in range(gains.trip_after - 1):
        b.update(measured(roll=0.4, t_ms=10 * i), np.zeros(2), np.zeros(2))
    assert not b.tripped
    b.update(measured(roll=0.0, t_ms=990), np.zeros(2), np.zeros(2))  # levelled: count restarts
    for _ in range(gains.trip_after - 1):
        b.update(tilted, np.zeros(2), np.zeros(2))
    assert not b.tripped
    b.update(tilted, np.zeros(2), np.zeros(2))
    assert b.tripped
