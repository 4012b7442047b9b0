"""Attacks and faults on the real robot-side processes (gait, servo bridge in MuJoCo) while two
busy processes load both cores: a reset under a hand held Open, a gait killed or frozen, a
future stamp and a flood for the lease. Each one moved the robot before the safety work."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from attacks import ATTACKS, Operator, Result, cpu_load, walking_robot
from rig import Rig

pytestmark = [pytest.mark.integration, pytest.mark.slow]


@pytest.fixture
def robot(tmp_path: Path) -> Iterator[tuple[Rig, Operator]]:
    with cpu_load(2), walking_robot(tmp_path / "attacks.log") as r_op:
        yield r_op


@pytest.mark.parametrize("attack", ATTACKS, ids=lambda a: a.__name__)
def test_the_robot_stays_safe(
    attack: Callable[[Rig, Operator], Result], robot: tuple[Rig, Operator]
) -> None:
    result = attack(*robot)
    assert result.safe, result
