"""The command preview shows what the robot does: its predicted body path agrees with the MuJoCo
robot walked by this gait service, within a stated tolerance."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")

from hyperpalm_gait.prediction_check import ANGLE_DEG, COMMANDS, POSITION_MM, compare

pytestmark = pytest.mark.slow


@pytest.mark.parametrize(("name", "fields"), COMMANDS, ids=[c[0] for c in COMMANDS])
def test_the_predicted_body_path_follows_the_sim(name: str, fields: dict[str, float]) -> None:
    gap = compare(name, fields)
    print(
        f"{name}: worst gap {gap.position_mm:.1f} mm, {gap.angle_deg:.1f} deg "
        f"over {gap.travel_mm:.0f} mm predicted"
    )
    assert gap.position_mm < POSITION_MM
    assert gap.angle_deg < ANGLE_DEG
