"""The figures every evaluation reports: accuracy on the five gestures, acceptance of true
gestures, rejection of None; and the reliability of the confidence."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from hyperpalm_gesture.training.data import NONE
from hyperpalm_gesture.training.mlp import open_set

METRICS = ("accuracy", "accepted", "accepted_correct", "rejected")


def source_scores(
    probs: npt.NDArray[np.float64], labels: npt.NDArray[np.int64], threshold: float
) -> dict[str, Any]:
    pred = open_set(probs, labels, threshold)
    gest = labels != NONE
    out: dict[str, Any] = {"n": len(labels), "n_gestures": int(gest.sum())}
    if gest.any():
        out["accuracy"] = float((probs[gest, :5].argmax(1) == labels[gest]).mean())
        out["accepted"] = float((pred[gest] != NONE).mean())
        out["accepted_correct"] = float((pred[gest] == labels[gest]).mean())
    if (~gest).any():
        out["rejected"] = float((pred[~gest] == NONE).mean())
        out["n_none"] = int((~gest).sum())
    return out
