"""The hand's own shape fitted to pixels and depth: what carries the frames whose palm the
camera cannot see, and what a trusted frame must agree with."""

import cv2
import numpy as np

from hyperpalm_hand_model import hand_shape
from hyperpalm_pose import create_estimator
from hyperpalm_pose.consistency import DRIVE_QUALITY
from hyperpalm_pose.geometry import palm_frame
from hyperpalm_pose.palm import PALM_OUTLINE
from hyperpalm_pose.shapefit import ShapeTracker
from hyperpalm_pose.sim.posed import PosedHand
from hyperpalm_pose.sim.render import D435
from hyperpalm_schemas.rotations import axis_rotation, geodesic_deg

K = D435


def truth(hand: PosedHand) -> tuple[np.ndarray, np.ndarray]:
    """(palm centre, hand axes) of the posed hand in the camera frame."""
    centre, axes = palm_frame(hand_shape().landmarks)
    return hand.rot @ centre + hand.pos, hand.rot @ axes


def palm_hidden(hand: PosedHand) -> np.ndarray:
    """The hand's depth with the inside of its palm gone (as when fingers cover it and the
    finger mask leaves nothing), the landmarks' own depth kept."""
    depth = hand.depth.copy()
    poly = hand.uv[list(PALM_OUTLINE)]
    inner = poly.mean(axis=0) + 0.85 * (poly - poly.mean(axis=0))
    mask = np.zeros(depth.shape, np.uint8)
    cv2.fillConvexPoly(mask, np.rint(inner).astype(np.int32), 1)
    depth[mask > 0] = 0.0
    return depth


def test_the_fit_ignores_the_world_landmarks_orientation(tilted_hand: PosedHand) -> None:
    # MediaPipe's world landmarks have the right shape but a wrong orientation: the fit takes
    # the rotation from the pixels and the depth.
    for turn in (axis_rotation(0, np.radians(12)), axis_rotation(1, np.radians(-15))):
        fit = ShapeTracker().fit(
            tilted_hand.uv, tilted_hand.world @ turn.T, tilted_hand.depth, K, 0.6, 0.04
        )
        assert fit is not None
        centre, axes = truth(tilted_hand)
        assert geodesic_deg(fit.rotation, axes) < 2.0
        assert np.linalg.norm(fit.position - centre) < 0.006
        assert abs(fit.scale - 1.0) < 0.05


def test_a_fit_that_is_not_a_hand_is_refused(tilted_hand: PosedHand) -> None:
    # World landmarks twice the size the pixels and the depth show: no hand is that shape.
    fit = ShapeTracker().fit(
        tilted_hand.uv, 2.5 * tilted_hand.world, tilted_hand.depth, K, 0.6, 0.04
    )
    assert fit is None


def test_a_hidden_palm_follows_the_hand_but_never_drives(tilted_hand: PosedHand) -> None:
    est = create_estimator("robust")
    first = est.estimate(tilted_hand.uv, tilted_hand.depth, K, world_m=tilted_hand.world)
    assert first is not None and first.quality >= DRIVE_QUALITY
    start, last = first.rotation, first.rotation
    for i in range(1, 16):
        turn = axis_rotation(2, np.radians(1.0 * i))
        hand = PosedHand(turn @ tilted_hand.rot, tilted_hand.pos)
        world = hand.world @ axis_rotation(0, np.radians(12.0)).T  # MediaPipe's tilt error
        res = est.estimate(hand.uv, palm_hidden(hand), K, world_m=world, stamp_s=i / 30)
        assert res is not None and res.has_depth
        assert res.quality < DRIVE_QUALITY and res.note
        last = res.rotation
    # The turn since the last trusted frame is the hand's, not the world landmarks' error.
    assert abs(geodesic_deg(last, start) - 15.0) < 3.0


def test_a_jump_never_drives_with_world_landmarks(tilted_hand: PosedHand) -> None:
    est = create_estimator("robust")
    for i in range(5):
        res = est.estimate(
            tilted_hand.uv, tilted_hand.depth, K, world_m=tilted_hand.world, stamp_s=i / 30
        )
        assert res is not None and res.quality >= DRIVE_QUALITY
    far = PosedHand(axis_rotation(2, np.radians(40)) @ tilted_hand.rot, tilted_hand.pos + 0.2)
    res = est.estimate(far.uv, far.depth, K, world_m=far.world, stamp_s=5 / 30)
    assert res is not None and res.quality < DRIVE_QUALITY


def palm_tilted(hand: PosedHand, deg: float) -> np.ndarray:
    """The hand's depth with the inside of its palm turned by ``deg`` about the image's
    vertical (as a finger across the palm or a curved palm turns the fitted plane), the
    landmarks' own depth at the knuckles kept."""
    depth = hand.depth.copy()
    poly = hand.uv[list(PALM_OUTLINE)]
    inner = poly.mean(axis=0) + 0.85 * (poly - poly.mean(axis=0))
    mask = np.zeros(depth.shape, np.uint8)
    cv2.fillConvexPoly(mask, np.rint(inner).astype(np.int32), 1)
    vv, uu = np.nonzero(mask)
    z = depth[vv, uu]
    ramp = np.tan(np.radians(deg)) * (uu - poly[:, 0].mean()) * z / K.fx
    depth[vv, uu] = np.where(z > 0, z + ramp, 0.0)
    return depth


def test_a_plane_off_the_shape_fit_neither_turns_the_pose_nor_stops_it(
    tilted_hand: PosedHand,
) -> None:
    # A plane 16° off for half a second, after a second in which plane and fit agreed: within
    # the trust bound, so the frames still drive, but the pose follows the fit, not the plane
    # (half and half it was 8° off).
    est = create_estimator("robust")
    _, axes = truth(tilted_hand)
    tilted = palm_tilted(tilted_hand, 16.0)
    for i in range(45):
        depth = tilted_hand.depth if i < 30 else tilted
        res = est.estimate(tilted_hand.uv, depth, K, world_m=tilted_hand.world, stamp_s=i / 30)
        assert res is not None and res.quality >= DRIVE_QUALITY
        if i >= 30:
            assert res.details["shape_deg"] > 12.0  # the plane is off
            assert geodesic_deg(res.rotation, axes) < 3.0


def test_sources_that_differ_throughout_still_learn_their_offset(
    tilted_hand: PosedHand,
) -> None:
    # Plane and fit 19° apart from the first frame on (as MediaPipe's shape and the depth of
    # the demo's photos): the track's own disagreement widens the bound, so the offset
    # between them is learned and the two come together.
    est = create_estimator("robust")
    tilted = palm_tilted(tilted_hand, 20.0)
    seen = []
    for i in range(120):
        res = est.estimate(tilted_hand.uv, tilted, K, world_m=tilted_hand.world, stamp_s=i / 30)
        assert res is not None and res.quality >= DRIVE_QUALITY
        seen.append(res.details["shape_deg"])
    assert seen[0] > 17.0 and seen[-1] < 0.6 * seen[0]
