"""The gesture MLP, run with onnxruntime: hand features -> label, confidence, probabilities.

Two committed models: ``default`` (``gesture_mlp.onnx``, the variant that generalised best
to sources it never saw) and ``paper`` (``gesture_mlp_paper.onnx``, the paper's 62-256-128
network). Each model's ``.json`` names its feature set and class order. A user profile
(``profile.py``) replaces the last layer with one fitted to that user's enrolment.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hyperpalm_gesture.features import FEATURE_SETS, is_degenerate
from hyperpalm_gesture.profile import Profile, model_digest
from hyperpalm_schemas.hand import GestureLabel

MODEL_DIR = Path(__file__).resolve().parent / "models"
DEFAULT_MODEL = MODEL_DIR / "gesture_mlp.onnx"
MODELS = {"default": DEFAULT_MODEL, "paper": MODEL_DIR / "gesture_mlp_paper.onnx"}
DEFAULT_THRESHOLD = 0.80  # chosen on leave-one-source-out (MODEL_CARD.md, "Threshold")


class ProfileMismatchError(ValueError):
    """The profile's head was fitted for another model."""


@dataclass(frozen=True)
class Prediction:
    """One hand's answer: ``label`` is None (GestureLabel.NONE) when the model is unsure."""

    label: GestureLabel
    confidence: float
    probabilities: dict[GestureLabel, float] = field(default_factory=dict)

    @property
    def raw_label(self) -> GestureLabel:
        """The most probable class, before the threshold."""
        return max(self.probabilities, key=lambda k: self.probabilities[k])


class GestureClassifier:
    """Loads ``gesture_mlp.onnx`` and its metadata (class order); thread-compatible, not safe."""

    def __init__(
        self,
        model_path: Path = DEFAULT_MODEL,
        threshold: float = DEFAULT_THRESHOLD,
        threads: int = 1,
    ) -> None:
        import onnxruntime as ort

        meta_path = model_path.with_suffix(".json")
        meta: dict[str, Any] = json.loads(meta_path.read_text())
        self.classes: tuple[GestureLabel, ...] = tuple(GestureLabel(c) for c in meta["classes"])
        self.metadata = meta
        self.model_path = model_path
        self.feature_set = str(meta.get("feature_set", "paper"))
        self._features, self.num_features = FEATURE_SETS[self.feature_set]
        self.profile: Profile | None = None
        self.threshold = float(threshold)
        options = ort.SessionOptions()
        options.intra_op_num_threads = threads
        options.inter_op_num_threads = 1
        self._session = ort.InferenceSession(
            str(model_path), options, providers=["CPUExecutionProvider"]
        )
        self._input = self._session.get_inputs()[0].name

    @classmethod
    def load(
        cls, threshold: float = DEFAULT_THRESHOLD, variant: str = "default"
    ) -> GestureClassifier:
        """A committed model: ``default`` or ``paper``."""
        return cls(MODELS[variant], threshold)

    def features(self, points: npt.ArrayLike) -> npt.NDArray[np.float32]:
        """(..., 21, 2+) points -> this model's features."""
        return self._features(points)

    def embedding(self, feats: npt.ArrayLike) -> npt.NDArray[np.float32]:
        """(N, F) features -> (N, H) last hidden layer (what a profile's head reads)."""
        x = np.ascontiguousarray(np.asarray(feats, dtype=np.float32).reshape(-1, self.num_features))
        return np.asarray(self._session.run(["embedding"], {self._input: x})[0], dtype=np.float32)

    def probabilities(self, feats: npt.ArrayLike) -> npt.NDArray[np.float32]:
        """(N, F) features -> (N, classes) softmax probabilities (the profile's, if set)."""
        x = np.ascontiguousarray(np.asarray(feats, dtype=np.float32).reshape(-1, self.num_features))
        if self.profile is None or self.profile.weight is None or self.profile.bias is None:
            out = self._session.run(["probabilities"], {self._input: x})[0]
            return np.asarray(out, dtype=np.float32)
        emb = self.embedding(x).astype(np.float64)
        z = emb @ self.profile.weight.T.astype(np.float64) + self.profile.bias
        e = np.exp(z - z.max(axis=1, keepdims=True))
        return np.asarray(e / e.sum(axis=1, keepdims=True), dtype=np.float32)

    def base_head(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """The model's own last layer (W, b), as the export wrote it into the metadata."""
        head = self.metadata["head"]
        return np.asarray(head["weight"], dtype=np.float64), np.asarray(head["bias"], np.float64)

    def use_profile(self, profile: Profile | None) -> None:
        """Classify with ``profile``'s head (None: the base model again)."""
        if profile is not None and profile.model_sha256 != model_digest(self.model_path):
            raise ProfileMismatchError(
                f"profile {profile.name!r} was fitted for another model; run hyperpalm enrol again"
            )
        self.profile = profile

    def labels(self, probs: npt.NDArray[np.float32]) -> list[GestureLabel]:
        """Thresholded labels for rows of probabilities (None below threshold or argmax None)."""
        top = probs.argmax(axis=1)
        return [
            self.classes[k] if probs[i, k] >= self.threshold else GestureLabel.NONE
            for i, k in enumerate(top)
        ]

    def predict(self, points_px: npt.ArrayLike, handedness: str | None = None) -> Prediction:
        """Classify one hand: (21, 2) or (21, 3) pixel points (x right, y down, z ignored).

        ``handedness`` ("Left", "Right" or None) is accepted but not needed: the features
        are made mirror-invariant from the landmark geometry itself.
        """
        pts = np.asarray(points_px, dtype=np.float64)
        if pts.shape not in ((21, 2), (21, 3)):
            raise ValueError(f"points_px must be (21, 2) or (21, 3), got {pts.shape}")
        if handedness not in (None, "Left", "Right"):
            raise ValueError(f"handedness must be 'Left', 'Right' or None, got {handedness!r}")
        if not np.isfinite(pts).all() or is_degenerate(pts):
            return Prediction(GestureLabel.NONE, 0.0, {c: 0.0 for c in self.classes})
        probs = self.probabilities(self.features(pts)[None, :])
        label = self.labels(probs)[0]
        row = probs[0]
        return Prediction(
            label=label,
            confidence=float(row.max()),
            probabilities={c: float(row[i]) for i, c in enumerate(self.classes)},
        )
