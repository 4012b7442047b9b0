"""The accuracy goals on small slices of the simulated UR3 benchmark and the many-hands one.

Deterministic (fixed seed, not one of the tuning seeds 1-3); the full run is
``bench/ur3_benchmark.py``. Four trajectories at 30 fps: one linear axis and the three
rotation axes (the angular goal is over all three; pitch alone is the hardest).
"""

import pytest

from hyperpalm_pose.paper import PaperEstimator
from hyperpalm_pose.robust import RobustEstimator
from hyperpalm_pose.sim.ur3 import Experiment, run_tracks, scores

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def results() -> dict[str, dict[str, float]]:
    e = Experiment(axes=("x", "roll", "pitch", "yaw"))
    tracks = run_tracks({"paper": PaperEstimator, "robust": RobustEstimator}, e, seed=21)
    return {name: scores(t) for name, t in tracks.items()}


def test_robust_meets_the_absolute_goals(results: dict[str, dict[str, float]]) -> None:
    robust = results["robust"]
    assert robust["linear_mm"] <= 4.0
    assert robust["angular_deg"] <= 1.5
    assert robust["missing"] == 0


def test_robust_is_at_least_twice_as_good_as_paper(results: dict[str, dict[str, float]]) -> None:
    paper, robust = results["paper"], results["robust"]
    assert paper["linear_mm"] >= 2 * robust["linear_mm"]
    assert paper["angular_deg"] >= 2 * robust["angular_deg"]


@pytest.fixture(scope="module")
def many_hands() -> dict[str, dict[str, float]]:
    """Six trajectories (one per axis), each with another photographed hand of the tuning set."""
    from hyperpalm_pose.sim.many_hands import ManyHands, Run, cases, run_case, summary
    from hyperpalm_pose.sim.real_hands import split

    makers = {
        "paper": (PaperEstimator, "centroid", True),
        "robust": (RobustEstimator, "palm", True),
        "nodepth": (RobustEstimator, "palm", False),
    }
    runs: dict[str, list[Run]] = {name: [] for name in makers}
    for case in cases(split(held_out=False), 6, seed=31):
        for name, run in run_case(makers, case, ManyHands()).items():
            runs[name].append(run)
    return {name: summary(r) for name, r in runs.items()}


def test_no_drivable_frame_is_far_off_on_real_hand_shapes(
    many_hands: dict[str, dict[str, float]],
) -> None:
    robust = many_hands["robust"]
    assert robust["worst_frame_deg"] <= 15.0 and robust["worst_frame_mm"] <= 30.0
    assert robust["drivable"] > 0.5  # and most frames still drive


def test_robust_meets_the_angular_goals_on_real_hand_shapes(
    many_hands: dict[str, dict[str, float]],
) -> None:
    # Most of these hands curl fingers over the palm: the shape fit carries their frames.
    robust = many_hands["robust"]
    assert robust["angular_deg"] <= 2.5 and robust["worst_angular_deg"] <= 6.0
    assert robust["linear_mm"] <= 3.0 and robust["worst_linear_mm"] <= 6.0


def test_robust_beats_paper_and_no_depth_on_real_hand_shapes(
    many_hands: dict[str, dict[str, float]],
) -> None:
    paper, robust, nodepth = many_hands["paper"], many_hands["robust"], many_hands["nodepth"]
    assert robust["linear_mm"] < min(paper["linear_mm"], nodepth["linear_mm"])
    assert robust["angular_deg"] < min(paper["angular_deg"], nodepth["angular_deg"])
