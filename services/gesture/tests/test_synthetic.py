"""The synthetic hands: MediaPipe-like rows of each class, that the shipped model reads as such."""

from __future__ import annotations

import numpy as np
import pytest

from hyperpalm_gesture.classifier import GestureClassifier
from hyperpalm_gesture.features import BONES
from hyperpalm_gesture.training.augment import BONE_PRIOR
from hyperpalm_gesture.training.data import (
    CLASSES,
    CLOSE,
    NONE,
    ONE,
    OPEN,
    THREE,
    TWO,
    Dataset,
    extended_fingers,
)
from hyperpalm_gesture.training.synthetic import (
    SOURCE,
    mediapipe_proportions,
    synthetic_dataset,
    synthetic_hands,
    with_synthetic,
)
from hyperpalm_hand_model import hand_shape

N = 200


@pytest.fixture(scope="module")
def hands() -> tuple[np.ndarray, np.ndarray]:
    return synthetic_hands({c: N for c in range(6)}, seed=3)


def test_rows_are_normalised_hands_with_depth(hands: tuple[np.ndarray, np.ndarray]) -> None:
    pts, labels = hands
    assert pts.shape == (6 * N, 21, 3) and np.bincount(labels).tolist() == [N] * 6
    assert np.isfinite(pts).all()
    np.testing.assert_allclose(pts[:, 0], 0.0, atol=1e-12)  # wrist at the origin
    np.testing.assert_allclose(np.linalg.norm(pts[..., :2], axis=-1).max(1), 1.0, rtol=1e-9)
    assert np.ptp(pts[..., 2], axis=1).min() > 0.0  # true depth, never flat


def test_same_seed_same_rows() -> None:
    a, _ = synthetic_hands({ONE: 5, THREE: 5}, seed=1)
    b, _ = synthetic_hands({ONE: 5, THREE: 5}, seed=1)
    c, _ = synthetic_hands({ONE: 5, THREE: 5}, seed=2)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


def test_bones_in_mediapipe_proportions() -> None:
    lm = mediapipe_proportions(hand_shape(flex_deg=np.array([0.0, 30.0, 60.0, 90.0])).landmarks)
    a, b = zip(*BONES, strict=True)
    bones = np.linalg.norm(lm[list(b)] - lm[list(a)], axis=-1)
    np.testing.assert_allclose(bones / np.linalg.norm(lm[9] - lm[0]), BONE_PRIOR, rtol=1e-9)


@pytest.mark.parametrize(("cls", "fingers"), [(ONE, 1), (TWO, 2), (OPEN, 4), (CLOSE, 0)])
def test_the_finger_check_counts_the_pattern(
    hands: tuple[np.ndarray, np.ndarray], cls: int, fingers: int
) -> None:
    """The data README's finger check (tip farther from the wrist than the PIP joint) agrees
    with the class for most rows, as it does for the real sources."""
    pts, labels = hands
    assert (extended_fingers(pts[labels == cls]) == fingers).mean() > 0.8


def test_the_shipped_model_reads_them_as_their_class(
    hands: tuple[np.ndarray, np.ndarray],
) -> None:
    """The committed default model, trained on real rows only, gives most synthetic hands
    their class: they look like MediaPipe's hands of real people."""
    pts, labels = hands
    clf = GestureClassifier.load()
    top = clf.probabilities(clf.features(pts * 300.0)).argmax(1)
    for cls in (ONE, TWO, THREE, OPEN, CLOSE, NONE):
        right = float((top[labels == cls] == cls).mean())
        assert right > 0.7, (CLASSES[cls], right)


def test_a_config_adds_its_rows_as_one_source() -> None:
    real = Dataset(
        np.zeros((3, 21, 3)), np.array([ONE, TWO, NONE]), np.array(["a"] * 3), np.array(["g"] * 3)
    )
    assert with_synthetic(real, {"name": "x"}, 0) is real
    more = with_synthetic(real, {"synthetic": {"Three": 4, "One": 2}}, 0)
    assert len(more) == 9 and set(more.sources[3:].tolist()) == {SOURCE}
    assert sorted(more.labels[3:].tolist()) == [ONE] * 2 + [THREE] * 4
    assert synthetic_dataset({"synthetic": {}}, 0) is None
