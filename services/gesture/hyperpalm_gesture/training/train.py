"""Train the paper's gesture MLP (62-256-128-K, batch norm, ReLU, softmax) and export ONNX.

One command, fixed seed, same bytes out on the same machine:

    PYTHONPATH=<torch dir> python -m hyperpalm_gesture.training.train

It first decides how to say "None": a 6th None class, or 5 classes with a probability
threshold only. Both are trained on 80 % of the training split and scored on the other 20 %
(never on the test split); the better one is then trained on the whole training split.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hyperpalm_gesture.classifier import DEFAULT_MODEL, DEFAULT_THRESHOLD
from hyperpalm_gesture.features import features
from hyperpalm_gesture.training.data import (
    CLASSES,
    NONE,
    Dataset,
    data_root,
    load_csvs,
    load_photo_cache,
    stratified_split,
)
from hyperpalm_gesture.training.export import export_onnx
from hyperpalm_schemas.rotations import planar_rotation

SEED = 20240613
TEST_FRACTION = 0.25
REPORT_DIR = Path(__file__).resolve().parents[2] / "reports"
CONFIG: dict[str, Any] = {
    "epochs": 60,
    "batch": 256,
    "lr": 2e-3,
    "weight_decay": 1e-4,
    "rotation_deg": 180.0,
    "scale": [0.5, 2.0],
    "mirror_p": 0.5,
    "foreshorten": [0.7, 1.0],
    "jitter": 0.015,
}


def full_dataset(root: Path) -> Dataset:
    """Keypoint CSVs plus the Sign-Language-Digits photo landmarks (HaGRID is held out)."""
    return Dataset.concat([load_csvs(root), load_photo_cache(source="sign-language-digits")])


def augment(points: npt.NDArray[np.float64], rng: np.random.Generator) -> npt.NDArray[np.float64]:
    """Random rotation, scale, mirror, foreshortening (out-of-plane tilt) and joint jitter."""
    n = len(points)
    p = points - points[:, :1]
    size = np.linalg.norm(p, axis=-1).max(axis=1)[:, None, None]
    p = p / np.maximum(size, 1e-9)
    # foreshortening: squash along a random direction, as a hand tilted out of plane looks
    phi = rng.uniform(0, np.pi, n)
    lo, hi = CONFIG["foreshorten"]
    squash = rng.uniform(lo, hi, n)
    u = np.stack([np.cos(phi), np.sin(phi)], axis=-1)[:, None, :]
    along = (p * u).sum(-1, keepdims=True)
    p = p + (squash[:, None, None] - 1.0) * along * u
    p = p + rng.normal(0.0, CONFIG["jitter"], p.shape)
    theta = np.deg2rad(rng.uniform(-CONFIG["rotation_deg"], CONFIG["rotation_deg"], n))
    p = np.einsum("kij,knj->kni", planar_rotation(theta), p)
    mirror = np.where(rng.random(n) < CONFIG["mirror_p"], -1.0, 1.0)
    p[..., 0] *= mirror[:, None]
    s_lo, s_hi = CONFIG["scale"]
    scale = rng.uniform(s_lo, s_hi, n)[:, None, None] * 200.0
    return np.asarray(p * scale + rng.uniform(0, 400, (n, 1, 2)), dtype=np.float64)


def class_targets(labels: npt.NDArray[np.int64], with_none: bool) -> npt.NDArray[np.int64]:
    return labels if with_none else labels[labels != NONE]


def train_model(
    train: Dataset, val: Dataset, with_none: bool, seed: int
) -> tuple[Any, list[dict[str, float]]]:
    """Train one MLP; returns (model in eval mode, per-epoch train/val accuracy)."""
    import torch
    from torch import nn

    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    if not with_none:
        train = train.subset(np.flatnonzero(train.labels != NONE))
    k = 6 if with_none else 5
    model = nn.Sequential(
        nn.Linear(62, 256), nn.BatchNorm1d(256), nn.ReLU(),
        nn.Linear(256, 128), nn.BatchNorm1d(128), nn.ReLU(),
        nn.Linear(128, k),
    )  # fmt: skip
    counts = np.bincount(train.labels, minlength=k).astype(np.float64)
    weights = torch.tensor(counts.sum() / (k * np.maximum(counts, 1)), dtype=torch.float32)
    loss_fn = nn.CrossEntropyLoss(weight=weights)
    opt = torch.optim.AdamW(
        model.parameters(), lr=CONFIG["lr"], weight_decay=CONFIG["weight_decay"]
    )
    epochs = CONFIG["epochs"]
    sched = torch.optim.lr_scheduler.OneCycleLR(
        opt,
        max_lr=CONFIG["lr"],
        total_steps=epochs * ((len(train) + CONFIG["batch"] - 1) // CONFIG["batch"]),
    )
    x_train_clean = torch.from_numpy(features(train.points))
    y_train = torch.from_numpy(train.labels)
    x_val = torch.from_numpy(features(val.points))
    y_val = torch.from_numpy(val.labels)
    history: list[dict[str, float]] = []
    for epoch in range(epochs):
        model.train()
        x = torch.from_numpy(features(augment(train.points, rng)))
        order = torch.from_numpy(rng.permutation(len(train)))
        for start in range(0, len(train), CONFIG["batch"]):
            idx = order[start : start + CONFIG["batch"]]
            if len(idx) < 2:
                continue
            opt.zero_grad()
            loss = loss_fn(model(x[idx]), y_train[idx])
            loss.backward()
            opt.step()
            sched.step()
        model.eval()
        with torch.no_grad():
            train_acc = float((model(x_train_clean).argmax(1) == y_train).float().mean())
            val_pred = model(x_val)[:, :5].argmax(1)  # closed-set accuracy over the five
            gest = y_val != NONE
            val_acc = float((val_pred[gest] == y_val[gest]).float().mean())
        history.append({"epoch": epoch + 1, "train_acc": train_acc, "val_acc": val_acc})
    model.eval()
    return model, history


def open_set_scores(
    probs: npt.NDArray[np.float32], labels: npt.NDArray[np.int64]
) -> dict[str, float]:
    """Rejection and acceptance at the default threshold (None if argmax None or unsure)."""
    top = probs.argmax(1)
    pred = np.where(probs.max(1) >= DEFAULT_THRESHOLD, top, NONE)
    gest = labels != NONE
    return {
        "rejected_non_gestures": float((pred[~gest] == NONE).mean()),
        "accepted_gestures": float((pred[gest] != NONE).mean()),
        "accepted_and_correct": float((pred[gest] == labels[gest]).mean()),
        "closed_set_accuracy": float((probs[gest, :5].argmax(1) == labels[gest]).mean()),
    }


def predict_torch(model: Any, data: Dataset) -> npt.NDArray[np.float32]:
    import torch

    with torch.no_grad():
        logits = model(torch.from_numpy(features(data.points)))
        return torch.softmax(logits, dim=1).numpy()


def choose_variant(train: Dataset, seed: int) -> tuple[bool, dict[str, Any]]:
    """Score both None strategies on a grouped 20 % validation part of the training split."""
    inner, val = stratified_split(train, 0.2, seed + 1)
    results: dict[str, Any] = {}
    for name, with_none in (("none_class", True), ("threshold_only", False)):
        model, _ = train_model(train.subset(inner), train.subset(val), with_none, seed)
        results[name] = open_set_scores(predict_torch(model, train.subset(val)), train.labels[val])
    score = {n: r["rejected_non_gestures"] + r["accepted_and_correct"] for n, r in results.items()}
    results["chosen"] = max(score, key=lambda n: score[n])
    return results["chosen"] == "none_class", results


def main(argv: list[str] | None = None) -> None:
    import torch

    parser = argparse.ArgumentParser(description="train the gesture MLP and export ONNX")
    parser.add_argument("--out", type=Path, default=DEFAULT_MODEL)
    parser.add_argument("--seed", type=int, default=SEED)
    args = parser.parse_args(argv)
    torch.set_num_threads(1)  # one thread: the same float sums, so the same weights
    torch.use_deterministic_algorithms(True)

    data = full_dataset(data_root())
    train_idx, test_idx = stratified_split(data, TEST_FRACTION, args.seed)
    train, test = data.subset(train_idx), data.subset(test_idx)
    with_none, selection = choose_variant(train, args.seed)
    print("variant selection (validation part of the training split):")
    print(json.dumps(selection, indent=2))
    model, history = train_model(train, test, with_none, args.seed)
    classes = list(CLASSES if with_none else CLASSES[:5])
    meta = {
        "classes": [c.value for c in classes],
        "variant": "none_class" if with_none else "threshold_only",
        "threshold": DEFAULT_THRESHOLD,
        "features": "hyperpalm_gesture.features v1: 42 canonical x,y + 20 bone lengths",
        "seed": args.seed,
        "config": CONFIG,
        "samples": {"train": len(train), "test": len(test)},
    }
    export_onnx(model, args.out, meta)
    REPORT_DIR.mkdir(parents=True, exist_ok=True)
    (REPORT_DIR / "training_history.json").write_text(json.dumps(history, indent=1) + "\n")
    (REPORT_DIR / "variant_selection.json").write_text(json.dumps(selection, indent=2) + "\n")
    last = history[-1]
    print(f"exported {args.out}: train acc {last['train_acc']:.4f}, test acc {last['val_acc']:.4f}")


if __name__ == "__main__":
    main()
