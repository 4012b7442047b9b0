"""Real hand shapes: MediaPipe world landmarks of 2,058 photographed hands, and their surface.

The landmarks come from the sign-language digit photos (218 people, every digit's hand shape;
ardamavi/Sign-Language-Digits-Dataset, Apache-2.0; see ``data/README.md``), extracted once by
``bench/extract_hands.py``. Each shape is put in hand axes (x to the thumb side, y wrist →
middle knuckle, z out of the palm, origin the palm centre) and dressed with capsules and a palm
slab so ``render.render_depth`` can ray-cast it.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from hyperpalm_hand_model import HandShape
from hyperpalm_pose.geometry import F64, MIDDLE_MCP, PALM, WRIST, palm_frame
from hyperpalm_schemas.rotations import rotvec_to_matrix

DATASET = Path(__file__).parent / "data" / "sign_digits.npz"

DIGIT_GESTURE = {1: "One", 2: "Two", 3: "Three", 5: "Open", 6: "Three"}
"""The paper's gesture for each digit (data README); the other digits are other hand shapes."""

HELD_OUT_BLOCK = 3
"""Photos are numbered in the order they were taken, about ten per person (one per digit):
blocks of 100 numbers (about ten people) with ``(photo // 100) % 4 == 3`` are held out."""

FINGER_RADII = (0.0085, 0.0090, 0.0085, 0.0075)
"""Index, middle, ring, pinky at the proximal phalanx (m, for a 9 cm palm)."""


@dataclass(frozen=True)
class RealHand:
    """One photographed hand in hand axes (metres, MediaPipe's own scale)."""

    landmarks: F64
    digit: int
    photo: int

    @property
    def gesture(self) -> str:
        return DIGIT_GESTURE.get(self.digit, "None")


def plausible(lm: F64) -> bool:
    """Drop failed detections: a palm of human size that is nearly flat."""
    length = float(np.linalg.norm(lm[MIDDLE_MCP] - lm[WRIST]))
    palm = lm[list(PALM)]
    flat = float(np.linalg.svd(palm - palm.mean(axis=0), compute_uv=False)[2])
    return 0.07 < length < 0.13 and flat < 0.012


@lru_cache(maxsize=1)
def load_hands() -> tuple[RealHand, ...]:
    """Every plausible hand of the dataset, in hand axes."""
    d = np.load(DATASET)
    out = []
    for w, digit, photo in zip(d["world_1e4m"], d["digit"], d["photo"], strict=True):
        world = w.astype(np.float64) / 1e4
        centre, rot = palm_frame(world)
        lm = (world - centre) @ rot
        if plausible(lm):
            out.append(RealHand(lm, int(digit), int(photo)))
    return tuple(out)


def split(held_out: bool) -> list[RealHand]:
    """The tuning hands or the held-out ones (whole blocks of people)."""
    return [h for h in load_hands() if ((h.photo // 100) % 4 == HELD_OUT_BLOCK) == held_out]


def flexed(lm: F64, flex_deg: F64, thumb_deg: float) -> F64:
    """The shape with each finger bent further by ``flex_deg`` (4,) at the MCP (PIP 1.2x, DIP
    0.8x) towards the palm, and the thumb swung by ``thumb_deg`` about its base."""
    out = lm.copy()
    axis = np.array([1.0, 0.0, 0.0])  # bending about hand x moves the tips towards +z
    for f in range(4):
        base = 5 + 4 * f
        for j, gain in enumerate((1.0, 1.2, 0.8)):
            pivot = out[base + j].copy()
            r = rotvec_to_matrix(axis * np.radians(flex_deg[f] * gain))
            out[base + j + 1 : base + 4] = (out[base + j + 1 : base + 4] - pivot) @ r.T + pivot
    r = rotvec_to_matrix(np.array([0.0, 0.0, 1.0]) * np.radians(thumb_deg))
    out[2:5] = (out[2:5] - out[1]) @ r.T + out[1]
    return out


def surface(lm: F64, scale: float) -> HandShape:
    """Capsules along every bone, a palm slab and a forearm, for landmarks ``lm`` x ``scale``."""
    lm = lm * scale
    size = float(np.linalg.norm(lm[MIDDLE_MCP] - lm[WRIST])) / 0.09
    caps: list[list[float]] = []
    for f, radius in enumerate(FINGER_RADII):
        base = 5 + 4 * f
        for k in range(3):
            r = radius * size * (1 - 0.08 * k)
            caps.append([*lm[base + k], *lm[base + k + 1], r])
        caps.append([*lm[WRIST], *lm[base], (0.011 if f < 3 else 0.009) * size])
    for a, b in ((5, 9), (9, 13), (13, 17)):
        caps.append([*lm[a], *lm[b], 0.010 * size])
    for k, r in enumerate((0.013, 0.012, 0.0105, 0.009)):
        caps.append([*lm[k], *lm[k + 1], r * size])
    caps.append([*lm[1], *lm[5], 0.011 * size])  # the thenar pad, thumb base to index knuckle
    forearm = lm[WRIST] + np.array([0.0, -0.12 * size, -0.004])
    caps.append([*lm[WRIST], *forearm, 0.027 * size])
    palm = lm[list(PALM)]
    half_w = float(np.ptp(palm[:, 0])) / 2
    lo, hi = float(palm[:, 1].min()), float(palm[:, 1].max())
    # The flat middle of a wide ellipsoid, cut to the metacarpals (as in ``hand_model.hand_shape``).
    centre = [0.0, (lo + hi) / 2, 0.0]
    axes = [2.1 * half_w, 0.9 * (hi - lo), 0.0125 * size]
    ell = np.array([[*centre, *axes, 1.3 * half_w, 0.58 * (hi - lo)]])
    return HandShape(lm, np.array(caps), ell)
