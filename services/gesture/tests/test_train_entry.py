"""The training entry point on the sample shipped in the repository: a few epochs end to end
give an ONNX model that the service's classifier loads and that has learnt the rows.

Needs torch (training only): ``make gesture-torch`` puts it in ``build/torch``, and ``make
train-gesture-check`` runs this test with it; without it the test is skipped.
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hyperpalm_gesture.classifier import GestureClassifier
from hyperpalm_gesture.training.data import load_keypoint_table
from hyperpalm_schemas.hand import GestureLabel

ROOT = Path(__file__).resolve().parents[3]
SAMPLE = Path(__file__).parent / "data" / "keypoints_sample.csv"
TORCH_DIR = ROOT / "build" / "torch"


def torch_path() -> str:
    if importlib.util.find_spec("torch") is not None:
        return ""
    if (TORCH_DIR / "torch").is_dir():
        return str(TORCH_DIR)
    pytest.skip("torch not installed (make gesture-torch)")


def test_training_on_the_sample_writes_a_model_the_service_loads(tmp_path: Path) -> None:
    extra = torch_path()
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(p for p in (extra, os.environ.get("PYTHONPATH", "")) if p),
    }
    cmd = [sys.executable, "-m", "hyperpalm_gesture.training.train", "--rows", str(SAMPLE),
           "--epochs", "30", "--only", "default", "--no-split", "--out", str(tmp_path)]  # fmt: skip
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    model = tmp_path / "gesture_mlp.onnx"
    meta = json.loads(model.with_suffix(".json").read_text())
    assert meta["samples"]["train"] == 272 and meta["config"]["epochs"] == 30
    clf = GestureClassifier(model)
    rows = load_keypoint_table(SAMPLE)
    probs = clf.probabilities(clf.features(rows.points))
    np.testing.assert_allclose(probs.sum(1), 1.0, atol=1e-5)
    assert (probs.argmax(1) == rows.labels).mean() > 0.8  # six classes: chance is ~0.3
    pred = clf.predict(rows.points[0, :, :2] * 300.0 + 200.0, "Right")
    assert pred.label in set(GestureLabel)
