import numpy as np
import pytest

from hyperpalm_pose.geometry import R_REF
from hyperpalm_pose.sim.posed import PosedHand
from hyperpalm_schemas.rotations import axis_rotation


@pytest.fixture
def tilted_hand() -> PosedHand:
    rot = axis_rotation(0, np.radians(15)) @ axis_rotation(1, np.radians(-10)) @ R_REF
    return PosedHand(rot, np.array([0.02, -0.01, 0.6]))
