"""Both feature sets ignore position, scale, in-plane rotation and mirroring; real hands."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from hyperpalm_gesture.features import (
    BONES,
    FEATURE_SETS,
    NUM_FEATURES,
    canonical_points,
    features,
    features_v2,
)
from hyperpalm_gesture.training.data import load_photo_cache


@pytest.fixture(scope="module")
def hands() -> np.ndarray:
    data = load_photo_cache()  # committed cache of real MediaPipe landmarks
    rng = np.random.default_rng(0)
    return data.points[rng.choice(len(data), 50, replace=False)][..., :2]


FeatureFn = Callable[[Any], np.ndarray]


@pytest.fixture(params=sorted(FEATURE_SETS))
def fn(request: pytest.FixtureRequest) -> FeatureFn:
    return FEATURE_SETS[request.param][0]


def rotate(p: np.ndarray, deg: float) -> np.ndarray:
    t = np.deg2rad(deg)
    r = np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])
    return p @ r.T


def test_shape_and_bones(hands: np.ndarray) -> None:
    f = features(hands)
    assert f.shape == (50, NUM_FEATURES) and f.dtype == np.float32
    assert len(BONES) == 20 and len({b for _, b in BONES}) == 20
    assert np.all(f[:, 42:] > 0)


@pytest.mark.parametrize("deg", [-170.0, -90.0, -33.0, 12.0, 90.0, 179.0])
def test_rotation_invariance(hands: np.ndarray, fn: FeatureFn, deg: float) -> None:
    np.testing.assert_allclose(fn(rotate(hands, deg)), fn(hands), atol=1e-5)


@pytest.mark.parametrize(("scale", "shift"), [(0.25, (0, 0)), (3.0, (640, -80)), (1.0, (-5, 9))])
def test_translation_and_scale_invariance(
    hands: np.ndarray, fn: FeatureFn, scale: float, shift: tuple
) -> None:
    moved = hands * scale + np.array(shift, dtype=float)
    np.testing.assert_allclose(fn(moved), fn(hands), atol=1e-5)


def test_mirror_invariance(hands: np.ndarray, fn: FeatureFn) -> None:
    # a left hand is a right hand seen in a mirror: flip x (and also y, with a rotation)
    np.testing.assert_allclose(fn(hands * [-1, 1]), fn(hands), atol=1e-5)
    np.testing.assert_allclose(fn(rotate(hands * [1, -1], 40)), fn(hands), atol=1e-5)


def test_z_is_ignored(hands: np.ndarray, fn: FeatureFn) -> None:
    with_z = np.concatenate([hands, np.random.default_rng(1).normal(size=(50, 21, 1))], -1)
    np.testing.assert_array_equal(fn(with_z), fn(hands))


def test_canonical_frame(hands: np.ndarray) -> None:
    q = canonical_points(hands)
    np.testing.assert_allclose(q[:, 0], 0.0, atol=1e-12)  # wrist at the origin
    np.testing.assert_allclose(q[:, 9, 0], 0.0, atol=1e-9)  # palm axis points up
    assert np.all(q[:, 9, 1] < 0)
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1).max(-1), 1.0)


def test_different_shapes_differ(hands: np.ndarray, fn: FeatureFn) -> None:
    f = fn(hands)
    assert np.abs(f[0] - f[1:]).max() > 0.05


def test_rejects_bad_shape() -> None:
    with pytest.raises(ValueError):
        features(np.zeros((20, 2)))


def test_v2_adds_bends_extension_and_gaps(hands: np.ndarray) -> None:
    f = features_v2(hands)
    assert f.shape == (50, 109) and np.isfinite(f).all()
    np.testing.assert_array_equal(f[:, :62], features(hands))
    straight = f[:, 92:97]  # MCP-to-tip over bone path, per finger
    assert np.all((straight > 0) & (straight <= 1.0 + 1e-6))
