import numpy as np
import pytest

from hyperpalm_hand_model import hand_shape
from hyperpalm_pose import create_estimator
from hyperpalm_pose.geometry import R_REF
from hyperpalm_pose.sim.posed import PosedHand
from hyperpalm_pose.sim.render import D435
from hyperpalm_schemas.camera_model import Intrinsics
from hyperpalm_schemas.rotations import axis_rotation, geodesic_deg

K = D435


def plane_depth(normal: np.ndarray, point: np.ndarray, k: Intrinsics = K) -> np.ndarray:
    """Depth image of the infinite plane through ``point`` with ``normal``."""
    uu, vv = np.meshgrid(np.arange(k.width, dtype=float), np.arange(k.height, dtype=float))
    rays = np.stack([(uu - k.cx) / k.fx, (vv - k.cy) / k.fy, np.ones_like(uu)], -1)
    z = (point @ normal) / (rays @ normal)
    return z.astype(np.float32)


@pytest.mark.parametrize("method", ["paper", "robust"])
def test_plane_normal_recovered(method: str) -> None:
    rot = axis_rotation(0, np.radians(20)) @ axis_rotation(1, np.radians(-15)) @ R_REF
    centre = np.array([0.03, 0.02, 0.55])
    depth = plane_depth(rot[:, 2], centre)
    flat = hand_shape(flex_deg=np.zeros(4)).landmarks
    flat[:, 2] = 0.0  # every landmark on the plane
    uv = K.project(flat @ rot.T + centre)
    res = create_estimator(method).estimate(uv, depth, K)
    assert res is not None and res.has_depth
    angle = np.degrees(np.arccos(min(1.0, abs(res.rotation[:, 2] @ rot[:, 2]))))
    assert angle < 0.5
    assert res.rotation[:, 2] @ rot[:, 2] > 0  # the palm side, not the back
    assert geodesic_deg(res.rotation, rot) < 1.0


def test_robust_recovers_rendered_pose(tilted_hand: PosedHand) -> None:
    res = create_estimator("robust").estimate(tilted_hand.uv, tilted_hand.depth, K)
    assert res is not None
    assert np.linalg.norm(res.position_m - tilted_hand.pos) < 0.004
    assert geodesic_deg(res.rotation, tilted_hand.rot) < 6.0
    assert res.quality > 0.8
    q = res.quaternion_wxyz
    assert abs(np.linalg.norm(q) - 1) < 1e-9
    assert np.all(np.abs(res.euler_deg) <= 180)


def test_relative_rotation_is_accurate() -> None:
    base = axis_rotation(1, np.radians(-5)) @ R_REF
    pos = np.array([0.0, 0.0, 0.6])
    est = create_estimator("robust", one_euro=False)
    a = PosedHand(base, pos)
    b = PosedHand(axis_rotation(0, np.radians(20)) @ base, pos)
    ra = est.estimate(a.uv, a.depth, K)
    rb = est.estimate(b.uv, b.depth, K)
    assert ra is not None and rb is not None
    assert abs(geodesic_deg(ra.rotation, rb.rotation) - 20.0) < 1.5
    assert np.linalg.norm(ra.position_m - rb.position_m) < 0.003


@pytest.mark.parametrize("method", ["paper", "robust"])
def test_holes_and_nan_do_not_break_it(method: str, tilted_hand: PosedHand) -> None:
    depth = tilted_hand.depth.copy()
    rng = np.random.default_rng(3)
    depth[rng.random(depth.shape) < 0.5] = 0.0
    depth[rng.random(depth.shape) < 0.05] = np.nan
    res = create_estimator(method).estimate(tilted_hand.uv, depth, K)
    assert res is not None
    assert np.isfinite(res.position_m).all() and np.isfinite(res.rotation).all()
    # "paper" reports the 21-landmark centroid, "robust" the palm centre.
    ref = tilted_hand.joints.mean(axis=0) if method == "paper" else tilted_hand.pos
    assert np.linalg.norm(res.position_m - ref) < 0.02


@pytest.mark.parametrize("method", ["paper", "robust"])
def test_no_depth_uses_world_landmarks(method: str, tilted_hand: PosedHand) -> None:
    est = create_estimator(method)
    for depth in (None, np.zeros((K.height, K.width), np.float32)):
        res = est.estimate(tilted_hand.uv, depth, K, world_m=tilted_hand.world)
        assert res is not None and not res.has_depth
        # Exact world landmarks explain the pixels: drivable, in the no-depth mode.
        assert 0.5 <= res.quality <= 0.65
        assert "no depth" in res.note
        assert np.linalg.norm(res.position_m - tilted_hand.pos) < 0.1 * tilted_hand.pos[2]
        assert geodesic_deg(res.rotation, tilted_hand.rot) < 10.0


def test_no_depth_without_world_landmarks_still_places_the_hand(tilted_hand: PosedHand) -> None:
    res = create_estimator("robust").estimate(tilted_hand.uv, None, K)
    assert res is not None and not res.has_depth and res.quality < 0.5
    assert abs(res.position_m[2] - tilted_hand.pos[2]) < 0.15 * tilted_hand.pos[2]


def test_reset_starts_a_new_track(tilted_hand: PosedHand) -> None:
    est = create_estimator("robust")
    first = est.estimate(tilted_hand.uv, tilted_hand.depth, K)
    other = PosedHand(axis_rotation(2, 0.5) @ tilted_hand.rot, tilted_hand.pos + 0.05)
    est.estimate(other.uv, other.depth, K)
    est.reset()
    again = est.estimate(tilted_hand.uv, tilted_hand.depth, K)
    assert first is not None and again is not None
    assert np.allclose(first.rotation, again.rotation) and np.allclose(
        first.position_m, again.position_m
    )


def test_outlier_landmark_is_rejected(tilted_hand: PosedHand) -> None:
    est = create_estimator("robust", one_euro=False)
    clean = est.estimate(tilted_hand.uv, tilted_hand.depth, K)
    uv = tilted_hand.uv.copy()
    uv[13] += [18.0, -12.0]  # ring knuckle jumps, as MediaPipe sometimes does
    bad = est.estimate(uv, tilted_hand.depth, K)
    assert clean is not None and bad is not None
    assert geodesic_deg(clean.rotation, bad.rotation) < 1.0
    assert bad.details["inliers"] == 4


def test_unknown_method() -> None:
    with pytest.raises(ValueError):
        create_estimator("magic")


def test_no_depth_quality_drops_when_the_shape_does_not_explain_the_pixels(
    tilted_hand: PosedHand,
) -> None:
    wrong = tilted_hand.world @ axis_rotation(0, np.radians(35)).T  # the world shape turned away
    res = create_estimator("robust").estimate(tilted_hand.uv, None, K, world_m=wrong)
    assert res is not None and res.quality < 0.5


def test_a_track_whose_learned_palm_stops_fitting_learns_it_again() -> None:
    """The track's palm is learned over its first trusted frames. When the palm seen later no
    longer fits it (here a palm 25 % smaller, as a palm learned on a fist is to the open
    hand) while the world landmarks, the knuckle gap and the palm outline agree, the track learns
    the palm again within a few frames instead of refusing the hand until it is lost."""
    rot = axis_rotation(0, np.radians(15)) @ axis_rotation(1, np.radians(-10)) @ R_REF
    pos = np.array([0.02, -0.01, 0.6])
    est = create_estimator("robust")
    qualities: list[float] = []
    for scale, frames in ((1.0, 40), (0.75, 30)):
        hand = PosedHand(rot, pos, shape=hand_shape(scale=scale))
        for _ in range(frames):
            t_s = len(qualities) / 30
            res = est.estimate(hand.uv, hand.depth, K, world_m=hand.world, stamp_s=t_s)
            assert res is not None
            qualities.append(res.quality)
    assert min(qualities[5:40]) >= 0.5  # the first palm drives
    assert max(qualities[40:42]) < 0.5  # the new palm does not fit the learned one
    assert min(qualities[50:]) >= 0.5  # learned again: it drives within a third of a second
