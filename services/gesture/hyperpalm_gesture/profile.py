"""A user's gesture profile: their enrolment samples and a classifier head fitted to them.

The base model's last hidden layer (its ``embedding`` output) stays as it is; only the last
layer is refitted, on the user's samples (each repeated with small out-of-plane tilts and
jitter), pulled towards the base weights so that what the user did not show keeps the
base behaviour. Plain numpy, well under a second for a full enrolment; no torch.

Profiles live in ``$XDG_CONFIG_HOME/hyperpalm/gesture-profiles/<name>.npz``
(``~/.config/...``); the gesture service loads one by its ``profile`` setting.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hyperpalm_schemas.hand import GestureLabel

F32 = npt.NDArray[np.float32]
F64 = npt.NDArray[np.float64]
NAME = re.compile(r"^[A-Za-z0-9_.-]{1,64}$")
# Augmentation of enrolment samples: a person holds a gesture a little differently each time.
ENROL_AUGMENT: dict[str, Any] = {
    "augment": "3d",
    "tilt_deg": 30.0,
    "finger_sigma": 0.04,
    "rotation_deg": 180.0,
    "scale": [0.7, 1.4],
    "mirror_p": 0.5,
    "jitter": 0.01,
}
COPIES_PER_CLASS = 240  # augmented rows per enrolled class
STRENGTH = 0.05  # pull towards the base weights (chosen on the keypoint sources; model card)


def profiles_dir() -> Path:
    base = os.environ.get("XDG_CONFIG_HOME") or str(Path.home() / ".config")
    return Path(base) / "hyperpalm" / "gesture-profiles"


def profile_path(name_or_path: str | Path) -> Path:
    """A bare name -> the file in ``profiles_dir()``; anything with a / or .npz is a path."""
    text = str(name_or_path)
    if "/" in text or text.endswith(".npz"):
        return Path(text).expanduser()
    if not NAME.match(text):
        raise ValueError(f"profile name must match {NAME.pattern}, got {text!r}")
    return profiles_dir() / f"{text}.npz"


def model_digest(model_path: Path) -> str:
    return hashlib.sha256(model_path.read_bytes()).hexdigest()


@dataclass
class Profile:
    """Enrolment samples (pixel points per label) and the head fitted for one base model."""

    name: str
    samples: dict[GestureLabel, F64] = field(default_factory=dict)
    weight: F32 | None = None
    bias: F32 | None = None
    model_sha256: str = ""
    info: dict[str, Any] = field(default_factory=dict)

    def save(self, path: Path) -> Path:
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays: dict[str, Any] = {f"points_{k.value}": v for k, v in self.samples.items()}
        if self.weight is not None and self.bias is not None:
            arrays["weight"], arrays["bias"] = self.weight, self.bias
        meta = {"name": self.name, "model_sha256": self.model_sha256, "info": self.info}
        arrays["meta"] = np.array(json.dumps(meta))
        tmp = path.with_suffix(".tmp.npz")
        np.savez_compressed(tmp, **arrays)
        tmp.replace(path)
        return path

    @classmethod
    def load(cls, path: Path) -> Profile:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            samples = {
                GestureLabel(k[len("points_") :]): np.asarray(z[k], dtype=np.float64)
                for k in z.files
                if k.startswith("points_")
            }
            weight = np.asarray(z["weight"], dtype=np.float32) if "weight" in z.files else None
            bias = np.asarray(z["bias"], dtype=np.float32) if "bias" in z.files else None
        return cls(meta["name"], samples, weight, bias, meta["model_sha256"], meta["info"])


def fit_head(
    embedding: F64,
    labels: npt.NDArray[np.int64],
    weight0: F64,
    bias0: F64,
    strength: float = STRENGTH,
    steps: int = 300,
    lr: float = 0.02,
) -> tuple[F32, F32]:
    """Last-layer weights minimising cross-entropy on (embedding, labels) plus
    ``strength`` x the squared distance to the base weights; full-batch Adam."""
    x = np.asarray(embedding, dtype=np.float64)
    k = weight0.shape[0]
    onehot = np.eye(k)[labels]
    counts = onehot.sum(0)
    row_w = (1.0 / np.maximum(counts, 1))[labels]  # every enrolled class weighs the same
    row_w = row_w / row_w.sum()
    w, b = weight0.astype(np.float64).copy(), bias0.astype(np.float64).copy()
    m_w, v_w = np.zeros_like(w), np.zeros_like(w)
    m_b, v_b = np.zeros_like(b), np.zeros_like(b)
    for t in range(1, steps + 1):
        z = x @ w.T + b
        z -= z.max(1, keepdims=True)
        p = np.exp(z)
        p /= p.sum(1, keepdims=True)
        g = (p - onehot) * row_w[:, None]
        g_w = g.T @ x + strength * (w - weight0)
        g_b = g.sum(0) + strength * (b - bias0)
        for param, grad, m, v in ((w, g_w, m_w, v_w), (b, g_b, m_b, v_b)):
            m *= 0.9
            m += 0.1 * grad
            v *= 0.999
            v += 0.001 * grad**2
            param -= lr * (m / (1 - 0.9**t)) / (np.sqrt(v / (1 - 0.999**t)) + 1e-8)
    return w.astype(np.float32), b.astype(np.float32)


def augmented_samples(
    samples: dict[GestureLabel, F64], classes: tuple[GestureLabel, ...], seed: int = 0
) -> tuple[F64, npt.NDArray[np.int64]]:
    """Every enrolled class to ``COPIES_PER_CLASS`` rows: the samples, then tilted copies."""
    from hyperpalm_gesture.training.augment import augment_3d

    rng = np.random.default_rng(seed)
    pts, ys = [], []
    for label, points in samples.items():
        if len(points) == 0:
            continue
        p = np.asarray(points, dtype=np.float64)
        if p.shape[-1] == 2:
            p = np.concatenate([p, np.full((*p.shape[:-1], 1), np.nan)], axis=-1)
        pick = rng.integers(0, len(p), COPIES_PER_CLASS)
        copies = augment_3d(p[pick], rng, ENROL_AUGMENT)
        copies = np.concatenate([copies, np.zeros((*copies.shape[:-1], 1))], axis=-1)
        pts.append(np.concatenate([p[..., :2], copies[..., :2]]))
        ys.append(np.full(len(p) + COPIES_PER_CLASS, classes.index(label)))
    return np.concatenate(pts), np.concatenate(ys).astype(np.int64)
