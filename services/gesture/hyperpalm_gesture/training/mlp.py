"""Train one gesture MLP (torch, CPU) and hand it back as plain numpy layers.

Linear-BatchNorm-ReLU blocks then a Linear; batch norm is folded into the weights at the
end, so the result runs with numpy (``forward``) or onnxruntime (``export.export_layers``)
with no torch. Every variant of the model card is a ``config`` dict; ``PAPER`` is the paper's
62-256-128 network with its 2-D augmentation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from hyperpalm_gesture.features import FEATURE_SETS
from hyperpalm_gesture.training.augment import augment_2d, augment_3d
from hyperpalm_gesture.training.data import NONE, Dataset

Layers = list[tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]]

PAPER: dict[str, Any] = {
    "name": "paper",
    "features": "paper",
    "hidden": [256, 128],
    "epochs": 60,
    "batch": 256,
    "lr": 2e-3,
    "weight_decay": 1e-4,
    "augment": "2d",
    "rotation_deg": 180.0,
    "scale": [0.5, 2.0],
    "mirror_p": 0.5,
    "foreshorten": [0.7, 1.0],
    "jitter": 0.015,
    "source_balance": 0.0,
}


@dataclass
class TrainedMLP:
    """Folded layers, the config that made them, and the softmax temperature."""

    layers: Layers
    config: dict[str, Any]
    temperature: float = 1.0

    def embedding(self, feats: npt.NDArray[np.float32]) -> npt.NDArray[np.float64]:
        """The last hidden layer (what a profile's head reads)."""
        h = np.asarray(feats, dtype=np.float64)
        for w, b in self.layers[:-1]:
            h = np.maximum(h @ w.T.astype(np.float64) + b, 0.0)
        return h

    def logits(self, feats: npt.NDArray[np.float32]) -> npt.NDArray[np.float64]:
        w, b = self.layers[-1]
        return np.asarray(self.embedding(feats) @ w.T.astype(np.float64) + b, dtype=np.float64)

    def featurise(self, points: npt.NDArray[np.float64]) -> npt.NDArray[np.float32]:
        fn, _ = FEATURE_SETS[self.config["features"]]
        return fn(points)

    def probabilities(self, points: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        return softmax(self.logits(self.featurise(points)) / self.temperature)


def softmax(z: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    e = np.exp(z - z.max(axis=1, keepdims=True))
    return np.asarray(e / e.sum(axis=1, keepdims=True), dtype=np.float64)


def augment(points: npt.NDArray[np.float64], rng: np.random.Generator, cfg: dict[str, Any]) -> Any:
    return augment_3d(points, rng, cfg) if cfg["augment"] == "3d" else augment_2d(points, rng, cfg)


def sample_weights(data: Dataset, k: int, source_balance: float) -> npt.NDArray[np.float64]:
    """Each class the same total weight; within a class, a row's weight goes as (rows of its
    source and class) ^ -source_balance, so 0 is plain class balance and 1 gives every
    source an equal share of each class it has."""
    key = np.char.add(data.sources.astype(str), np.char.add("|", data.labels.astype(str)))
    _, inv, n = np.unique(key, return_inverse=True, return_counts=True)
    w = n[inv].astype(np.float64) ** -source_balance
    for c in range(k):
        m = data.labels == c
        if m.any():
            w[m] *= m.sum() / w[m].sum() * len(data) / (k * m.sum())
    return np.asarray(w / w.mean(), dtype=np.float64)


def augmented_pool(data: Dataset, cfg: dict[str, Any], seed: int) -> npt.NDArray[np.float32]:
    """(epochs, N, features): one fresh augmentation of every row per epoch, made once so
    the leave-one-source-out folds share it (each fold takes its own rows)."""
    rng = np.random.default_rng(seed)
    fn, n_in = FEATURE_SETS[cfg["features"]]
    pool = np.empty((cfg["epochs"], len(data), n_in), dtype=np.float32)
    for e in range(cfg["epochs"]):
        pool[e] = fn(augment(data.points, rng, cfg))
    return pool


def train(
    data: Dataset,
    cfg: dict[str, Any],
    seed: int,
    k: int = 6,
    pool: npt.NDArray[np.float32] | None = None,
) -> TrainedMLP:
    """Train on every row of ``data`` (labels 0..k-1), a fresh augmentation each epoch
    (``pool``: the epochs' augmented features of exactly these rows, made beforehand)."""
    import torch
    from torch import nn

    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    n_in = FEATURE_SETS[cfg["features"]][1]
    if pool is None:
        pool = augmented_pool(data, cfg, seed + 1)
    mods: list[Any] = []
    width = n_in
    for h in cfg["hidden"]:
        mods += [nn.Linear(width, h), nn.BatchNorm1d(h), nn.ReLU()]
        width = h
    mods.append(nn.Linear(width, k))
    model = nn.Sequential(*mods)
    weights = torch.from_numpy(sample_weights(data, k, cfg.get("source_balance", 0.0)))
    opt = torch.optim.AdamW(model.parameters(), lr=cfg["lr"], weight_decay=cfg["weight_decay"])
    steps = (len(data) + cfg["batch"] - 1) // cfg["batch"]
    sched = torch.optim.lr_scheduler.OneCycleLR(
        opt, max_lr=cfg["lr"], total_steps=cfg["epochs"] * steps
    )
    y = torch.from_numpy(data.labels)
    smooth = float(cfg.get("label_smoothing", 0.0))
    for epoch in range(cfg["epochs"]):
        model.train()
        x = torch.from_numpy(pool[epoch])
        order = torch.from_numpy(rng.permutation(len(data)))
        for start in range(0, len(data), cfg["batch"]):
            idx = order[start : start + cfg["batch"]]
            if len(idx) < 2:
                continue
            opt.zero_grad()
            losses = nn.functional.cross_entropy(
                model(x[idx]), y[idx], reduction="none", label_smoothing=smooth
            )
            loss = (losses * weights[idx].float()).mean()
            loss.backward()
            opt.step()
            sched.step()
    model.eval()
    from hyperpalm_gesture.training.export import fold_layers

    return TrainedMLP(fold_layers(model), dict(cfg))


TEMPERATURES = np.exp(np.linspace(np.log(0.25), np.log(8.0), 121))  # steps of 2.9 %


def fit_temperature(logits: npt.NDArray[np.float64], labels: npt.NDArray[np.int64]) -> float:
    """The softmax temperature of ``TEMPERATURES`` that minimises the negative
    log-likelihood of the labels."""

    def nll(t: float) -> float:
        p = softmax(logits / t)
        return float(-np.log(np.maximum(p[np.arange(len(labels)), labels], 1e-12)).mean())

    return float(min(TEMPERATURES, key=nll))


def open_set(
    probs: npt.NDArray[np.float64], labels: npt.NDArray[np.int64], threshold: float
) -> npt.NDArray[np.int64]:
    """Thresholded class per row (NONE when the top class is None or below threshold)."""
    top = probs.argmax(1)
    return np.asarray(np.where(probs.max(1) >= threshold, top, NONE), dtype=np.int64)
