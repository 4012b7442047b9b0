"""The committed ONNX models on real hands shipped in the repository, and the public API."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from hyperpalm_gesture import GestureClassifier
from hyperpalm_gesture.classifier import DEFAULT_THRESHOLD
from hyperpalm_gesture.training.data import CLASSES, NONE, load_photo_cache
from hyperpalm_schemas.hand import GestureLabel as G

SAMPLE = Path(__file__).resolve().parent / "data" / "keypoints_sample.csv"


@pytest.fixture(scope="module", params=["default", "paper"])
def clf(request: pytest.FixtureRequest) -> GestureClassifier:
    return GestureClassifier.load(variant=request.param)


def sample() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    with SAMPLE.open(newline="") as f:
        rows = list(csv.DictReader(f))
    pts = np.array([[float(r[f"{a}{i}"]) for i in range(21) for a in "xy"] for r in rows])
    labels = np.array([CLASSES.index(G(r["label"])) for r in rows])
    return pts.reshape(-1, 21, 2), labels, np.array([r["source"] for r in rows])


def test_the_shipped_sample_is_classified(clf: GestureClassifier) -> None:
    """272 licensed rows of 33 webcam sources (seen in training: a check of the whole path,
    features to onnxruntime; the held-out figures are leave-one-source-out, in the report)."""
    pts, y, _ = sample()
    probs = clf.probabilities(clf.features(pts))
    pred = np.array([CLASSES.index(lab) for lab in clf.labels(probs)])
    gest = y != NONE
    assert (probs[gest, :5].argmax(1) == y[gest]).mean() >= 0.95
    assert (pred[~gest] == NONE).mean() >= 0.85
    assert (pred[gest] != NONE).mean() >= 0.85


def test_hagrid_photos_never_trained_on(clf: GestureClassifier) -> None:
    hagrid = load_photo_cache(source="hagrid")
    by_file = {
        Path(str(g)).stem: (p, int(y))
        for g, p, y in zip(hagrid.groups, hagrid.points, hagrid.labels, strict=True)
    }
    for name in ("fist", "one", "peace", "three", "palm"):
        pts, y = by_file[name]
        assert clf.predict(pts, "Right").label == CLASSES[y], name


def test_prediction_api(clf: GestureClassifier) -> None:
    pts = load_photo_cache(source="hagrid").points[1][:, :2]
    p2 = clf.predict(pts, None)
    p3 = clf.predict(np.concatenate([pts, np.zeros((21, 1))], axis=1), "Left")
    assert p2.label == p3.label and set(p2.probabilities) == set(clf.classes)
    assert sum(p2.probabilities.values()) == pytest.approx(1.0, abs=1e-4)
    assert p2.confidence == pytest.approx(max(p2.probabilities.values()))
    assert p2.raw_label == max(p2.probabilities, key=lambda k: p2.probabilities[k])
    mirrored = pts * [-1, 1] + [384, 0]  # the same hand seen in a mirror: a left hand
    assert clf.predict(mirrored, "Left").label == p2.label


def test_default_load_and_metadata() -> None:
    clf = GestureClassifier.load()
    paper = GestureClassifier.load(variant="paper")
    assert paper.feature_set == "paper" and paper.num_features == 62
    assert paper.metadata["config"]["hidden"] == [256, 128]
    assert clf.classes == CLASSES and clf.threshold == DEFAULT_THRESHOLD
    assert clf.metadata["temperature"] > 0
    w, b = clf.base_head()
    emb = clf.embedding(clf.features(load_photo_cache(source="hagrid").points))
    z = emb.astype(np.float64) @ w.T + b
    p = np.exp(z - z.max(1, keepdims=True))
    p /= p.sum(1, keepdims=True)
    hagrid = load_photo_cache(source="hagrid").points
    assert np.allclose(p, clf.probabilities(clf.features(hagrid)), atol=1e-4)


def test_threshold_turns_unsure_into_none() -> None:
    strict = GestureClassifier.load(threshold=1.0)
    pts = load_photo_cache(source="hagrid").points
    assert all(strict.predict(p).label == G.NONE for p in pts[:5])


def test_bad_inputs(clf: GestureClassifier) -> None:
    with pytest.raises(ValueError):
        clf.predict(np.zeros((20, 2)))
    with pytest.raises(ValueError):
        clf.predict(np.zeros((21, 2)), "left")
    assert clf.predict(np.zeros((21, 2))).label == G.NONE  # no extent, no hand shape
    assert clf.predict(np.full((21, 2), np.nan)).label == G.NONE
    assert CLASSES.index(G.NONE) == NONE


def test_shipped_choices_are_the_leave_one_source_out_ones() -> None:
    """The default variant and threshold are the ones the LOSO figures chose, and the model
    card and README carry those figures."""
    from hyperpalm_gesture.training import report
    from hyperpalm_gesture.training.configs import DEFAULT

    loso = json.loads((report.REPORT_DIR / "loso.json").read_text())["variants"]
    assert report.choose_threshold(loso[DEFAULT]["threshold_sweep"]) == DEFAULT_THRESHOLD
    assert GestureClassifier.load().metadata["variant"] == DEFAULT
    table = report.headline(loso)
    for doc in report.DOCS:
        assert table in doc.read_text(), doc.name
