"""How far a hand may turn out of the image plane: photos with real z, rotated in 3-D.

    PYTHONPATH=<torch dir> python -m hyperpalm_gesture.training.tilt_eval

Each variant is trained on every source but the Sign-Language-Digits photos, the only rows
with MediaPipe's z. Those photos are then turned about a random axis in the image plane by
0-60 degrees (a true 3-D rotation of their landmarks, projected back) and scored at the
shipped threshold with no temperature; writes ``reports/tilt.json``.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from hyperpalm_gesture.classifier import DEFAULT_THRESHOLD
from hyperpalm_gesture.training.augment import normalise, tilt
from hyperpalm_gesture.training.configs import CONFIGS, DEFAULT
from hyperpalm_gesture.training.data import Dataset, data_root, full_dataset
from hyperpalm_gesture.training.metrics import source_scores
from hyperpalm_gesture.training.mlp import softmax, train
from hyperpalm_gesture.training.train import REPORT_DIR, SEED

ANGLES = (0, 15, 30, 45, 60)
PHOTOS = "sign-language-digits"


def tilted(points: Any, angle: float, seed: int) -> Any:
    """Every hand turned by exactly ``angle`` degrees about a random in-plane axis."""
    return tilt(normalise(points), np.random.default_rng(seed), angle, exact_deg=angle)


def evaluate(data: Dataset, names: tuple[str, ...], seed: int = SEED) -> dict[str, Any]:
    held = data.sources == PHOTOS
    train_part, photos = data.subset(np.flatnonzero(~held)), data.subset(np.flatnonzero(held))
    out: dict[str, Any] = {}
    for name in names:
        model = train(train_part, CONFIGS[name], seed)
        rows = {}
        for angle in ANGLES:
            pts = tilted(photos.points, angle, seed)
            probs = softmax(model.logits(model.featurise(pts)))
            rows[str(angle)] = source_scores(probs, photos.labels, DEFAULT_THRESHOLD)
        out[name] = rows
        print(name, {a: round(r["accepted_correct"], 3) for a, r in rows.items()}, flush=True)
    return out


def main() -> None:
    import torch

    torch.set_num_threads(1)
    result = evaluate(full_dataset(data_root()), ("paper", DEFAULT))
    (REPORT_DIR / "tilt.json").write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()
