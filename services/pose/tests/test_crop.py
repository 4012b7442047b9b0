"""Cropping the depth to the hand changes no estimate."""

import numpy as np
import pytest

from hyperpalm_pose import create_estimator
from hyperpalm_pose.crop import crop_to_hand
from hyperpalm_pose.sim.posed import PosedHand
from hyperpalm_pose.sim.render import D435

SCALE = 0.001


@pytest.mark.parametrize("method", ["paper", "robust"])
def test_the_crop_gives_the_full_frame_pose(method: str, tilted_hand: PosedHand) -> None:
    raw = np.nan_to_num(tilted_hand.depth / SCALE).round().astype(np.uint16)
    # Off the half-pixel grid, so rounding a landmark agrees before and after the shift.
    uv = tilted_hand.uv + 0.123
    full = create_estimator(method).estimate(uv, raw.astype(np.float32) * np.float32(SCALE), D435)
    cuv, cdepth, ck = crop_to_hand(uv, raw, SCALE, D435)
    crop = create_estimator(method).estimate(cuv, cdepth, ck)
    assert full is not None and crop is not None
    assert cdepth.size < raw.size / 4, "the crop is much smaller than the frame"
    # The same pixels either way; only the order of BLAS's sums may differ, which its SVDs and
    # least squares amplify by their condition number: a micron / 1e-6 holds on any BLAS.
    np.testing.assert_allclose(crop.position_m, full.position_m, atol=1e-6)
    np.testing.assert_allclose(crop.rotation, full.rotation, atol=1e-6)
    assert crop.quality == pytest.approx(full.quality)


def test_a_hand_at_the_border_is_clipped_to_the_frame(tilted_hand: PosedHand) -> None:
    raw = np.full((D435.height, D435.width), 600, dtype=np.uint16)
    uv = tilted_hand.uv - tilted_hand.uv.min(axis=0) - 5.0  # some landmarks off the image
    cuv, cdepth, ck = crop_to_hand(uv, raw, SCALE, D435)
    assert cdepth.shape == (ck.height, ck.width) and ck.cx == D435.cx and ck.cy == D435.cy
    np.testing.assert_array_equal(cuv, uv)
    assert float(cdepth[0, 0]) == pytest.approx(0.6)
