"""The legs drawing agrees with hyperpalm_robot's kinematics and link lengths."""

from __future__ import annotations

import numpy as np

from hyperpalm_console.legs import leg_chain, legs_view
from hyperpalm_robot.description import LEGS, ROBOT
from hyperpalm_robot.kinematics import body_fk, standing_angles


def test_chain_links_have_the_robot_lengths_and_end_at_the_fk_foot() -> None:
    rng = np.random.default_rng(1)
    for _ in range(50):
        q = rng.uniform([-0.6, -1.0, -2.7] * 4, [0.6, 2.2, -0.25] * 4)
        feet = body_fk(q)
        for i, leg in enumerate(LEGS):
            hip, plane, knee, foot = leg_chain(q[3 * i : 3 * i + 3], leg)
            assert np.allclose(foot, feet[i])
            assert np.isclose(np.linalg.norm(plane - hip), ROBOT.abduction_offset_m)
            assert np.isclose(np.linalg.norm(knee - plane), ROBOT.upper_length_m)
            assert np.isclose(np.linalg.norm(foot - knee), ROBOT.lower_length_m)


def test_standing_pose_puts_every_foot_at_stand_height_under_its_hip() -> None:
    view = legs_view(list(standing_angles()))
    chains = view["chains"]
    assert isinstance(chains, dict)
    for leg, chain in chains.items():
        hip, _plane, knee, foot = np.asarray(chain)
        assert np.isclose(foot[2], -ROBOT.stand_height_m, atol=1e-3), leg
        assert np.isclose(foot[0], hip[0], atol=1e-3), leg
        assert knee[0] < foot[0]  # hyperpalm_robot: the knee points backwards
