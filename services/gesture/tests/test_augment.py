"""The 3-D augmentation: a lifted hand keeps its bone lengths when tilted; other hands."""

from __future__ import annotations

import numpy as np
import pytest

from hyperpalm_gesture.features import BONES
from hyperpalm_gesture.training.augment import (
    BONE_PRIOR,
    augment_3d,
    bone_priors,
    lift_z,
    normalise,
    tilt,
    vary_fingers,
)
from hyperpalm_gesture.training.data import load_photo_cache

CFG = {"rotation_deg": 180.0, "scale": [0.5, 2.0], "mirror_p": 0.5, "jitter": 0.0,
       "tilt_deg": 50.0, "finger_sigma": 0.1}  # fmt: skip


@pytest.fixture(scope="module")
def hands() -> np.ndarray:
    return load_photo_cache(source="sign-language-digits").points[:200]


def bone_lengths_3d(p: np.ndarray) -> np.ndarray:
    a, b = zip(*BONES, strict=True)
    return np.linalg.norm(p[:, list(b)] - p[:, list(a)], axis=-1)


def test_priors_are_the_photos_medians(hands: np.ndarray) -> None:
    full = load_photo_cache(source="sign-language-digits").points
    np.testing.assert_allclose(bone_priors(full), BONE_PRIOR, atol=0.006)


def test_lift_fills_only_missing_z(hands: np.ndarray) -> None:
    p = normalise(hands)
    no_z = p.copy()
    no_z[..., 2] = np.nan
    lifted = lift_z(no_z)
    assert np.isfinite(lifted).all()
    np.testing.assert_array_equal(lifted[..., :2], p[..., :2])
    np.testing.assert_array_equal(lift_z(p), p)  # real z kept
    assert (lifted[..., 2] <= 0).all()  # curled fingers come towards the camera


def test_tilt_is_a_rotation(hands: np.ndarray) -> None:
    p = normalise(hands)
    t = tilt(p, np.random.default_rng(0), 60.0)
    np.testing.assert_allclose(bone_lengths_3d(t), bone_lengths_3d(p), atol=1e-9)
    assert np.abs(t[..., :2] - p[..., :2]).max() > 0.05  # and it moves the projection


def test_finger_variation_changes_lengths_not_topology(hands: np.ndarray) -> None:
    p = normalise(hands)
    v = vary_fingers(p, np.random.default_rng(1), 0.1)
    ratio = bone_lengths_3d(v) / bone_lengths_3d(p)
    assert ratio.min() >= 0.6 - 1e-9 and ratio.max() <= 1.4 + 1e-9
    assert ratio.std() > 0.02
    np.testing.assert_allclose(v[:, 0], 0.0)


def test_augment_3d_gives_pixel_hands(hands: np.ndarray) -> None:
    out = augment_3d(hands, np.random.default_rng(2), CFG)
    assert out.shape == (len(hands), 21, 2) and np.isfinite(out).all()
    spans = out.max(1) - out.min(1)
    assert (spans > 10).all() and (spans < 1000).all()
